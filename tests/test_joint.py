"""joint: every pair of an unbounded buffer, every task weighing the same in each step, with the others' steps and batch size."""
from __future__ import annotations

import copy

import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.methods import make_method
from llftc_bench.methods.joint import stratified_sizes
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS

FEAT = 3


def rows(task, n, seed):
    gen = torch.Generator().manual_seed(seed)
    return TensorDict({"features": torch.randn(n, FEAT, generator=gen), "action": torch.randint(NUM_ACTIONS, (n,), generator=gen),
                       "object": torch.full((n,), -1), "B": torch.randn(n, generator=gen), "task": torch.full((n,), task),
                       "epoch": torch.zeros(n, dtype=torch.int64), "episode": torch.zeros(n, dtype=torch.int64)},
                      batch_size=[n])


def mlp(seed=0):
    torch.manual_seed(seed)
    return torch.nn.Sequential(torch.nn.Linear(FEAT, 8), torch.nn.Tanh(), torch.nn.Linear(8, NUM_ACTIONS))


def params_of(net):
    return torch.cat([p.detach().reshape(-1) for p in net.parameters()]).clone()


def buffer_of(*parts):
    buf = SharedBuffer(capacity=None, feature_dim=FEAT, headroom=200)
    for p in parts:
        buf.extend(p)
    return buf


def test_loss_is_the_mean_of_the_per_task_losses_on_a_1_and_9_entry_buffer():
    buf = buffer_of(rows(0, 1, seed=1), rows(1, 9, seed=2))
    net = mlp(3)
    ref = copy.deepcopy(net)
    l0 = F.cross_entropy(ref(buf.entries(tasks=[0])["features"]), buf.entries(tasks=[0])["action"])
    l1 = F.cross_entropy(ref(buf.entries(tasks=[1])["features"]), buf.entries(tasks=[1])["action"])
    balanced = 0.5 * (l0 + l1)
    entry_mean = 0.1 * l0 + 0.9 * l1               # what the unbalanced loss would be
    assert abs(float((balanced - entry_mean).detach())) > 1e-2
    j = make_method("joint", net, lr=0.5, steps=1, batch_size=None, optimizer="sgd")
    before = params_of(net)
    stats = j.update(1, buf)
    assert stats["ce"] == pytest.approx(float(balanced.detach()), abs=1e-6)
    assert stats["entries"] == 10 and stats["tasks"] == 2
    grads = torch.autograd.grad(balanced, list(ref.parameters()))
    expected = before - 0.5 * torch.cat([g.reshape(-1) for g in grads])
    torch.testing.assert_close(params_of(net), expected, atol=1e-6, rtol=0)


@pytest.mark.parametrize("counts, batch, expected", [
    ([1, 9], 4, [1, 3]), ([5, 5, 5], 4, [2, 1, 1]), ([2, 2], 10, [2, 2]), ([0, 7, 1], 6, [0, 5, 1]),
    ([3, 100], 50, [3, 47]), ([10], 3, [3])])
def test_stratified_sizes_by_hand(counts, batch, expected):
    assert stratified_sizes(counts, batch) == expected


def test_minibatch_is_stratified_and_the_budget_is_the_others():
    buf = buffer_of(rows(0, 1, seed=1), rows(1, 9, seed=2), rows(2, 20, seed=3))
    j = make_method("joint", mlp(), lr=0.1, steps=3, batch_size=6, seed=5)
    entries = j.train_entries(2, buf)
    for _ in range(4):
        batch = j.minibatch(entries)
        assert batch.batch_size[0] == 6
        assert [int((batch["task"] == k).sum()) for k in range(3)] == [1, 3, 2]   # 6 over 3 tasks, task 0 has 1
        assert len(set(batch["seq"].tolist())) == 6                             # without replacement
    stats = j.update(2, buf)
    assert stats["steps"] == 3 == make_method("er", mlp(), steps=3, batch_size=6).update(2, buf)["steps"]
