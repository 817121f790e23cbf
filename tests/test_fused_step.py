"""GEM's and A-GEM's fused step (methods/fused.py): one forward and one backward give g and the memories' rows.

References: a closed form (a linear net at zero weights), one ``torch.autograd.grad`` per task, and
the same method unfused (``fuse = False``: the loss's own backward, then the memories'), which the
fused step must equal bit for bit (its promise: a run's results do not change).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.methods import make_method
from llftc_bench.methods.agem import AGEM
from llftc_bench.methods.gem import GEM
from llftc_bench.methods.gradients import SMALL_GROUP
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS
from tests.test_methods import Twice

FEAT = 3


class UnfusedGEM(GEM):
    fuse = False


class UnfusedAGEM(AGEM):
    fuse = False


def task_rows(task: int, features: list[list[float]], actions: list[int]) -> TensorDict:
    n = len(actions)
    return TensorDict({
        "features": torch.tensor(features, dtype=torch.float32), "action": torch.tensor(actions),
        "object": torch.full((n,), -1), "B": torch.arange(n, dtype=torch.float32),
        "task": torch.full((n,), task), "epoch": torch.zeros(n, dtype=torch.int64),
        "episode": torch.zeros(n, dtype=torch.int64)}, batch_size=[n])


def random_rows(task: int, n: int, seed: int) -> TensorDict:
    gen = torch.Generator().manual_seed(seed)
    return task_rows(task, (torch.randn(n, FEAT, generator=gen) * 2).tolist(),
                     torch.randint(NUM_ACTIONS, (n,), generator=gen).tolist())


def buffer(*parts: TensorDict) -> SharedBuffer:
    buf = SharedBuffer(capacity=300, feature_dim=FEAT, headroom=200)
    for p in parts:
        buf.extend(p)
    return buf


def hand_buffer() -> SharedBuffer:
    """Current task 3 (6 rows), past tasks 0 (5 rows), 1 (2 rows: below SMALL_GROUP, taken on its own), 2 (7 rows)."""
    return buffer(
        task_rows(0, [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [2, 0, -1]], [0, 0, 1, 2, 0]),
        task_rows(3, [[1, 0, 0], [0, 2, 0], [0, 0, 3], [-1, 0, 0], [1, 1, 1], [0, -2, 1]], [5, 5, 6, 7, 5, 6]),
        task_rows(1, [[0, 1, 1], [3, 0, 0]], [9, 9]),
        task_rows(2, [[1, 2, 3], [0, 0, -1], [2, 2, 0], [-1, -1, -1], [0, 3, 0], [1, 0, 2], [4, 0, 0]],
                  [1, 3, 3, 1, 3, 4, 1]))


def half_step(method, task: int, buf: SharedBuffer):
    """What Method.update does up to after_backward, for one step: returns (loss, g, past, M)."""
    batch = method.minibatch(method.train_entries(task, buf))
    method.optimizer.zero_grad(set_to_none=True)
    ce = method.data_loss(batch)
    penalty = method.loss_penalty(task, buf)
    method.backward(ce + penalty, penalty)
    past, M = method.step_gradients(task, buf)
    return ce, method.current_gradient(), past, M


def zero_linear() -> torch.nn.Linear:
    net = torch.nn.Linear(FEAT, NUM_ACTIONS)
    with torch.no_grad():
        net.weight.zero_()
        net.bias.zero_()
    return net


def closed_form(entries: TensorDict) -> np.ndarray:
    """At zero weights the softmax is uniform, so the mean cross-entropy's gradient is, per output c,
    mean_i (1/C - [y_i = c]) x_i for the weight row and mean_i (1/C - [y_i = c]) for the bias."""
    x = entries["features"].double().numpy()
    onehot = np.eye(NUM_ACTIONS)[entries["action"].numpy()]
    r = 1.0 / NUM_ACTIONS - onehot                           # (n, C)
    return np.concatenate([(r.T @ x / len(x)).reshape(-1), r.mean(0)])


def per_task(net: torch.nn.Module, entries: TensorDict) -> torch.Tensor:
    loss = F.cross_entropy(net(entries["features"]), entries["action"])
    return torch.cat([g.reshape(-1) for g in torch.autograd.grad(loss, list(net.parameters()))])


def params(net: torch.nn.Module) -> torch.Tensor:
    return torch.cat([p.detach().reshape(-1) for p in net.parameters()]).clone()


def test_fused_gradients_of_a_zero_linear_net_are_the_closed_form():
    buf = hand_buffer()
    net = zero_linear()
    gem = make_method("gem", net)
    ce, g, past, M = half_step(gem, 3, buf)
    assert g.data_ptr() == net.weight.grad.data_ptr()       # p.grad are views of the fused pass's row 0
    assert float(ce) == pytest.approx(math.log(NUM_ACTIONS), rel=1e-6)
    np.testing.assert_allclose(g.double().numpy(), closed_form(buf.entries(tasks=[3])), atol=1e-7, rtol=0)
    assert past.tasks == [0, 1, 2] and M.shape == (3, g.numel())
    for row, k in zip(M, past.tasks, strict=True):
        np.testing.assert_allclose(row.double().numpy(), closed_form(buf.entries(tasks=[k])), atol=1e-7, rtol=0)


@pytest.mark.parametrize("make_net", [lambda: PolicyNet(FEAT), zero_linear], ids=["policy", "linear"])
def test_fused_gem_rows_are_the_per_task_autograd_gradients(make_net):
    torch.manual_seed(4)
    buf = buffer(random_rows(0, 30, 1), random_rows(2, 3, 2), random_rows(1, 12, 3), random_rows(4, 20, 4))
    net = make_net()
    gem = make_method("gem", net)
    ce, g, past, M = half_step(gem, 4, buf)
    assert g.data_ptr() == next(net.parameters()).grad.data_ptr()
    cur = buf.entries(tasks=[4])
    torch.testing.assert_close(ce.detach(), F.cross_entropy(net(cur["features"]), cur["action"]).detach(),
                               atol=1e-6, rtol=0)
    torch.testing.assert_close(g, per_task(net, cur), atol=1e-6, rtol=0)
    assert past.tasks == [0, 1, 2]
    torch.testing.assert_close(M, torch.stack([per_task(net, buf.entries(tasks=[k])) for k in past.tasks]),
                               atol=1e-6, rtol=0)


def test_fused_agem_reference_is_the_autograd_gradient_of_its_sample():
    buf = buffer(random_rows(0, 30, 1), random_rows(1, 12, 3), random_rows(2, 9, 4))
    torch.manual_seed(0)
    net = PolicyNet(FEAT)
    agem = make_method("agem", net, sample_size=17, seed=7)
    _, g, past, M = half_step(agem, 2, buf)
    mem = past.entries
    sample = mem[torch.randperm(mem.batch_size[0], generator=torch.Generator().manual_seed(7))[:17]]
    assert M.shape == (1, g.numel()) and g.data_ptr() == next(net.parameters()).grad.data_ptr()
    torch.testing.assert_close(g, per_task(net, buf.entries(tasks=[2])), atol=1e-6, rtol=0)
    torch.testing.assert_close(M[0], per_task(net, sample), atol=1e-6, rtol=0)


class Penalised(GEM):
    """A parameter-dependent penalty, 1/2 |W|^2 of the first layer: its gradient W adds to g."""

    def loss_penalty(self, task, buf):
        return 0.5 * (self.params[0] ** 2).sum()


def test_a_penalty_s_gradient_is_added_to_the_fused_one():
    buf = hand_buffer()
    torch.manual_seed(1)
    net = torch.nn.Linear(FEAT, NUM_ACTIONS)
    _, g, _, _ = half_step(Penalised(net), 3, buf)
    expected = per_task(net, buf.entries(tasks=[3]))
    expected[: FEAT * NUM_ACTIONS] += net.weight.detach().reshape(-1)
    torch.testing.assert_close(g, expected, atol=1e-6, rtol=0)


def twice_net() -> torch.nn.Module:
    """One Linear applied twice: outside the batched pass, so the step is unfused."""
    torch.manual_seed(2)
    return Twice()


@pytest.mark.parametrize("case", ["small batch", "twice"])
def test_where_fusing_does_not_apply_the_step_is_the_unfused_one(case):
    cur = SMALL_GROUP - 1 if case == "small batch" else 12
    buf = buffer(random_rows(0, 30, 1), random_rows(1, 2, 2), random_rows(3, cur, 3))
    net = twice_net() if case == "twice" else PolicyNet(FEAT)
    gem = make_method("gem", net)
    _, g, past, M = half_step(gem, 3, buf)
    torch.testing.assert_close(g, per_task(net, buf.entries(tasks=[3])), atol=1e-6, rtol=0)
    torch.testing.assert_close(M, torch.stack([per_task(net, buf.entries(tasks=[k])) for k in past.tasks]),
                               atol=1e-6, rtol=0)


def realistic() -> SharedBuffer:
    return buffer(*[random_rows(k, n, 10 + k) for k, n in enumerate([60, 37, 3, 60, 25])])


@pytest.fixture
def one_thread():
    """torch on one thread, as runs are (cli/build.py): with more, MKL splits a product's rows among its
    threads by the batch's size, and a row can round differently in a batch of another size."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.mark.usefixtures("one_thread")
@pytest.mark.parametrize("optimizer", ["sgd", "adam"])
@pytest.mark.parametrize("name, kwargs", [("gem", {}), ("gem", {"memory_batch": 8, "batch_size": 9}),
                                          ("agem", {"sample_size": 50}), ("agem", {"batch_size": 4})])
def test_fused_update_equals_the_unfused_bit_for_bit(optimizer, name, kwargs):
    """Three updates of four steps: the same parameters, losses, stats and generator state (draw order kept)."""
    buf = realistic()
    runs = []
    for cls in ((GEM, UnfusedGEM) if name == "gem" else (AGEM, UnfusedAGEM)):
        torch.manual_seed(0)
        m = cls(PolicyNet(FEAT), lr=0.01, steps=4, optimizer=optimizer, seed=3, **kwargs)
        stats = [m.update(4, buf) for _ in range(3)]
        runs.append((params(m.net), stats, m.generator.get_state()))
    (p_fused, s_fused, gen_fused), (p_ref, s_ref, gen_ref) = runs
    assert torch.equal(p_fused, p_ref)
    assert s_fused == s_ref and torch.equal(gen_fused, gen_ref)
    assert s_ref[0]["projections"] >= 1 or name == "agem"
