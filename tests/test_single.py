"""single: one fresh network and optimizer per task, trained on that task's entries alone, tested per task."""
from __future__ import annotations

import copy
import io

import torch
import torch.nn.functional as F
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.methods import make_method
from llftc_bench.methods.single import init_seed
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS

FEAT = 3


def rows(task, n, seed):
    gen = torch.Generator().manual_seed(seed)
    return TensorDict({"features": torch.randn(n, FEAT, generator=gen),
                       "action": torch.randint(NUM_ACTIONS, (n,), generator=gen),
                       "object": torch.full((n,), -1), "B": torch.randn(n, generator=gen),
                       "task": torch.full((n,), task), "epoch": torch.zeros(n, dtype=torch.int64),
                       "episode": torch.zeros(n, dtype=torch.int64)}, batch_size=[n])


def buffer():
    buf = SharedBuffer(capacity=300, feature_dim=FEAT, headroom=200)
    for k, n in enumerate((7, 5, 6)):
        buf.extend(rows(k, n, seed=k + 1))
    return buf


def flat(net):
    return torch.cat([p.detach().reshape(-1) for p in net.parameters()]).clone()


def independent_init(task, seed=0):
    """What task ``task``'s fresh net must be: a PolicyNet whose Linears are re-drawn, in module order,
    from torch.manual_seed(init_seed(seed, task))."""
    net = PolicyNet(FEAT)
    torch.manual_seed(init_seed(seed, task))
    for m in net.modules():
        if isinstance(m, torch.nn.Linear):
            m.reset_parameters()
    return net


def test_each_task_trains_its_own_fresh_network_on_its_own_entries():
    buf = buffer()
    torch.manual_seed(123)
    m = make_method("single", PolicyNet(FEAT), lr=0.5, steps=1, optimizer="sgd", seed=0)
    rng_state = torch.get_rng_state()
    untrained = {k: flat(m.net_for(k)) for k in range(3)}
    assert torch.equal(torch.get_rng_state(), rng_state)          # the global generator is left alone
    for k in range(3):
        torch.testing.assert_close(untrained[k], flat(independent_init(k)), atol=0, rtol=0)
    assert not torch.equal(untrained[0], untrained[1])
    for task in (0, 1):
        m.before_task(task, buf)
        m.update(task, buf)
        # the independent SGD step from task's fresh init on task's entries only
        ref = independent_init(task)
        e = buf.entries(tasks=[task])
        grads = torch.autograd.grad(F.cross_entropy(ref(e["features"]), e["action"]), list(ref.parameters()))
        expected = flat(ref) - 0.5 * torch.cat([g.reshape(-1) for g in grads])
        torch.testing.assert_close(flat(m.net_for(task)), expected, atol=1e-6, rtol=0)
    torch.testing.assert_close(flat(m.net_for(2)), untrained[2], atol=0, rtol=0)  # untrained task: its fresh net
    assert m.net_for(0) is not m.net_for(1) and m.net is m.net_for(1)
    # the same seed gives the same inits whatever the template's weights; another seed others
    other = make_method("single", PolicyNet(FEAT), seed=0)
    assert torch.equal(flat(other.net_for(2)), untrained[2])
    assert not torch.equal(flat(make_method("single", PolicyNet(FEAT), seed=1).net_for(2)), untrained[2])


def test_optimizer_state_is_per_task():
    buf = buffer()
    m = make_method("single", PolicyNet(FEAT), lr=0.01, steps=2, optimizer="adam")
    m.update(0, buf)
    state0 = copy.deepcopy(m.optimizers[0].state_dict())
    m.update(1, buf)
    m.update(1, buf)
    assert int(m.optimizers[0].state_dict()["state"][0]["step"]) == 2 == int(state0["state"][0]["step"])
    assert int(m.optimizers[1].state_dict()["state"][0]["step"]) == 4
    assert m.optimizers[0] is not m.optimizers[1]


def test_state_dict_carries_every_network():
    buf = buffer()
    kw = dict(lr=0.05, steps=2, batch_size=4, seed=3, optimizer="adam")
    a = make_method("single", PolicyNet(FEAT), **kw)
    for task in (0, 1, 0):
        a.before_task(task, buf)
        a.update(task, buf)
    a.net_for(2)
    blob = io.BytesIO()
    torch.save(a.state_dict(), blob)
    blob.seek(0)
    b = make_method("single", PolicyNet(FEAT), **kw)
    b.load_state_dict(torch.load(blob, weights_only=True))
    assert sorted(b.nets) == [0, 1, 2] and b.current == 0
    for k in range(3):
        assert torch.equal(flat(a.net_for(k)), flat(b.net_for(k)))
    for task in (1, 2, 0):
        a.update(task, buf)
        b.update(task, buf)
        assert torch.equal(flat(a.net_for(task)), flat(b.net_for(task)))
