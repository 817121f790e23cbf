"""Methods: GEM's QP against an independent solver, EWC and A-GEM by hand, data access, checkpoints, NaN guard."""
from __future__ import annotations

import copy
import io

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from scipy.optimize import minimize, nnls
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.methods import METHODS, DivergedError, NonFiniteLossError, make_method
from llftc_bench.methods.agem import project_agem
from llftc_bench.methods.base import flat_grad
from llftc_bench.methods.ewc import EWC, diagonal_fisher, ewc_penalty
from llftc_bench.methods.gem import GEM, project_gem
from llftc_bench.methods.gradients import SMALL_GROUP, GroupGradients
from llftc_bench.methods.memories import PastMemories
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS

FEAT = 3


def rows(task, n, action=None, seed=0, feature_dim=FEAT):
    gen = torch.Generator().manual_seed(seed)
    act = torch.randint(NUM_ACTIONS, (n,), generator=gen) if action is None else torch.full((n,), action)
    return TensorDict({
        "features": torch.randn(n, feature_dim, generator=gen),
        "action": act,
        "object": torch.full((n,), -1),
        "B": torch.randn(n, generator=gen),
        "task": torch.full((n,), task),
        "epoch": torch.zeros(n, dtype=torch.int64),
        "episode": torch.zeros(n, dtype=torch.int64),
    }, batch_size=[n])


def make_buffer(*parts, capacity=300):
    buf = SharedBuffer(capacity=capacity, feature_dim=FEAT, headroom=200)
    for p in parts:
        buf.extend(p)
    return buf


def mlp(seed=0):
    torch.manual_seed(seed)
    return torch.nn.Sequential(torch.nn.Linear(FEAT, 8), torch.nn.Tanh(), torch.nn.Linear(8, NUM_ACTIONS))


def params_of(net):
    return torch.cat([p.detach().reshape(-1) for p in net.parameters()]).clone()


# ---------------------------------------------------------------- GEM projection

def reference_dual(g, G, margin, eps):
    """The same dual solved independently: v = margin + u, and the QP in u >= 0 is a non-negative
    least squares problem ||A u - c||^2 with A = [G^T; sqrt(eps) I], c = [-(g + G^T m); -sqrt(eps) m]
    (expanding it gives 1/2 u^T (GG^T + eps I) u + u^T (G g + (GG^T + eps I) m) + const)."""
    g, G = np.asarray(g, float), np.asarray(G, float)
    t = G.shape[0]
    m = np.full(t, margin)
    A = np.vstack([G.T, np.sqrt(eps) * np.eye(t)])
    c = np.concatenate([-(g + G.T @ m), -np.sqrt(eps) * m])
    u, _ = nnls(A, c, maxiter=10_000)
    v = m + u
    return g + G.T @ v, v


def conflicting_instance(rng, t, p):
    G = rng.normal(size=(t, p))
    g = rng.normal(size=p) - 1.5 * G[0]          # make sure at least row 0 conflicts
    assert (G @ g < 0).any()
    return torch.tensor(g), torch.tensor(G)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("margin, eps", [(0.5, 1e-3), (0.0, 1e-3), (0.5, 0.0), (0.0, 0.0)])
def test_project_gem_matches_independent_dual_solve(seed, margin, eps):
    rng = np.random.default_rng(seed)
    t = [1, 2, 3, 4, 5, 2][seed]
    g, G = conflicting_instance(rng, t, p=12)
    g_tilde, ok = project_gem(g, G, margin=margin, eps=eps)
    ref, v = reference_dual(g.numpy(), G.numpy(), margin, eps)
    assert ok
    np.testing.assert_allclose(g_tilde.numpy(), ref, atol=1e-6, rtol=0)
    dots = G.numpy() @ g_tilde.numpy()
    # KKT: G g~ = lambda - eps v with lambda >= 0, so eps = 0 gives every <g~, g_k> >= 0
    assert (dots >= -eps * v - 1e-8).all()
    if eps == 0.0:
        assert (dots >= -1e-8).all()


@pytest.mark.parametrize("t", [1, 3])
def test_project_gem_equals_primal_projection_of_shifted_gradient(t):
    """With eps = 0 the margin-m dual is the projection of g' = g + m sum_k g_k onto {z: G z >= 0}."""
    g, G = conflicting_instance(np.random.default_rng(11 + t), t, p=6)
    Gn = G.numpy()
    gp = g.numpy() + 0.5 * Gn.sum(0)
    res = minimize(lambda z: 0.5 * np.sum((z - gp) ** 2), gp, jac=lambda z: z - gp, method="SLSQP",
                   constraints=[{"type": "ineq", "fun": lambda z: Gn @ z, "jac": lambda z: Gn}],
                   options={"ftol": 1e-12, "maxiter": 500})
    assert res.success
    g_tilde, ok = project_gem(g, G, margin=0.5, eps=0.0)
    assert ok
    np.testing.assert_allclose(g_tilde.numpy(), res.x, atol=1e-6)


def test_project_gem_returns_g_when_nothing_conflicts():
    G = torch.tensor([[1.0, 0.0, 2.0], [0.0, 1.0, 0.0]], dtype=torch.float64)
    g = torch.tensor([1.0, 0.0, -0.5], dtype=torch.float64)      # dots: 0.0 and 0.0 -> no conflict
    g_tilde, ok = project_gem(g, G, margin=0.5)
    assert ok and torch.equal(g_tilde, g)
    g_tilde, ok = project_gem(g, G[:0], margin=0.5)
    assert ok and torch.equal(g_tilde, g)


def test_project_gem_failed_solve_falls_back_to_agem():
    # two identical conflicting rows and eps = 0: G G^T is singular, quadprog raises "not positive definite"
    G = torch.tensor([[1.0, 0.0], [1.0, 0.0]], dtype=torch.float64)
    g = torch.tensor([-1.0, 2.0], dtype=torch.float64)
    g_tilde, ok = project_gem(g, G, margin=0.5, eps=0.0)
    assert not ok
    # A-GEM against the mean row (1, 0): g - (-1 / 1) (1, 0) = (0, 2)
    np.testing.assert_allclose(g_tilde.numpy(), [0.0, 2.0], atol=1e-12)
    _, ok = project_gem(g, G, margin=0.5, eps=1e-3)               # the reference's eps cures it
    assert ok


def linear_net(seed=0):
    torch.manual_seed(seed)
    return torch.nn.Linear(FEAT, NUM_ACTIONS)


def test_gem_update_applies_projected_step_and_counts_fallbacks(monkeypatch):
    # same features, different actions: for a linear net the gradients conflict exactly:
    # (p - e_1).(p - e_0) (|x|^2 + 1) < 0 whenever p_0 + p_1 > |p|^2
    x = rows(0, 6, action=0, seed=3)
    past0, past2 = x.clone(), x.clone()
    past2["task"] = torch.full((6,), 2)
    cur = x.clone()
    cur["task"] = torch.full((6,), 1)
    cur["action"] = torch.full((6,), 1)
    buf = make_buffer(past0, cur, past2)

    net = linear_net()
    method = make_method("gem", net, lr=0.1, memory_strength=0.5, eps=1e-3)
    before = params_of(net)
    ref_net = copy.deepcopy(net)
    ref = make_method("finetune", ref_net, lr=0.1)
    g = ref.grad_of(buf.entries(tasks=[1]))
    G = torch.stack([ref.grad_of(buf.entries(tasks=[k])) for k in (0, 2)])
    assert (G @ g < 0).all()
    stats = method.update(1, buf)
    expected, _ = project_gem(g, G, margin=0.5, eps=1e-3)
    torch.testing.assert_close(params_of(net), before - 0.1 * expected, atol=1e-6, rtol=0)
    assert stats["projections"] == 1 and stats["fallbacks"] == 0 and stats["past_tasks"] == 2

    # a failed QP solve: the step uses A-GEM's, and it is counted. The failure is quadprog's own error
    # for a singular P, raised here by hand: with these rounded gradient rows, whether G G^T (eps = 0)
    # comes out singular depends on the CPU's rounding (it did on one machine and not on another);
    # test_project_gem_failed_solve_falls_back_to_agem makes quadprog itself fail on exact rows
    import llftc_bench.methods.gem as gem_module

    def singular(*args):
        raise ValueError("matrix G is not positive definite")

    monkeypatch.setattr(gem_module.quadprog, "solve_qp", singular)
    net2 = linear_net()
    gem0 = make_method("gem", net2, lr=0.1, eps=0.0)
    stats = gem0.update(1, buf)
    assert stats["fallbacks"] == 1 and gem0.total_fallbacks == 1
    agem_g, _ = project_agem(g, G.mean(0))
    torch.testing.assert_close(params_of(net2), before - 0.1 * agem_g, atol=1e-6, rtol=0)
    assert gem0.state_dict()["extra"]["total_fallbacks"] == 1


# ---------------------------------------------------------------- batched per-task gradients

def per_task_autograd(net, features, actions, sizes):
    """One torch.autograd.grad of the mean cross-entropy per group: the reference for GroupGradients."""
    out, start = [], 0
    params = [p for p in net.parameters() if p.requires_grad]
    for n in sizes:
        loss = torch.nn.functional.cross_entropy(net(features[start: start + n]), actions[start: start + n])
        out.append(torch.cat([g.reshape(-1) for g in torch.autograd.grad(loss, params)]))
        start += n
    return torch.stack(out)


class Scaled(torch.nn.Module):
    """A parameter outside any nn.Linear: GroupGradients must take its per-group path."""

    def __init__(self):
        super().__init__()
        self.inner = mlp()
        self.scale = torch.nn.Parameter(torch.tensor(1.5))

    def forward(self, x):
        return self.scale * self.inner(x)


class Twice(torch.nn.Module):
    """One Linear applied twice: the batched pass cannot split its gradient, GroupGradients must notice."""

    def __init__(self):
        super().__init__()
        self.a = torch.nn.Linear(FEAT, FEAT)
        self.out = torch.nn.Linear(FEAT, NUM_ACTIONS)

    def forward(self, x):
        return self.out(torch.tanh(self.a(torch.tanh(self.a(x)))))


@pytest.mark.parametrize("make_net", [lambda: PolicyNet(FEAT), mlp, linear_net, Scaled, Twice],
                         ids=["policy", "tanh", "linear", "scaled", "twice"])
def test_group_gradients_equal_per_task_autograd(make_net):
    torch.manual_seed(3)
    net = make_net()
    sizes = [37, 1, 60, SMALL_GROUP - 1, SMALL_GROUP, 12]      # uneven, and groups below the small-group bound
    features = torch.randn(sum(sizes), FEAT) * 3
    actions = torch.randint(NUM_ACTIONS, (sum(sizes),))
    gg = GroupGradients(net, [p for p in net.parameters()])
    got = gg(features, actions, sizes)
    ref = per_task_autograd(net, features, actions, sizes)
    assert (gg.layout is None) == (make_net in (Scaled, Twice))      # the batched pass only where it is exact
    assert got.shape == ref.shape == (len(sizes), sum(p.numel() for p in net.parameters()))
    torch.testing.assert_close(got, ref, atol=1e-6, rtol=0)
    assert (ref.abs().sum(1) > 0).all()                            # every row a real gradient


def test_group_gradients_reject_bad_sizes():
    gg = GroupGradients(mlp(), list(mlp().parameters()))
    with pytest.raises(ValueError, match=r"sizes \[2, 0\] \(each >= 1\) must sum to the 2 rows"):
        gg(torch.zeros(2, FEAT), torch.zeros(2, dtype=torch.int64), [2, 0])


def test_gem_memory_gradients_are_the_per_task_gradients_of_the_buffer():
    buf = make_buffer(rows(0, 9, seed=1), rows(3, 2, seed=2), rows(1, 14, seed=3), rows(2, 7, seed=4))
    net = PolicyNet(FEAT)
    gem = make_method("gem", net)
    past, G = gem.memory_gradients(1, buf)
    assert past == [0, 2, 3]
    ref = torch.stack([gem.grad_of(buf.entries(tasks=[k])) for k in past])
    torch.testing.assert_close(G, ref, atol=1e-6, rtol=0)
    assert gem.memory_gradients(0, make_buffer(rows(0, 5)))[0] == []


@pytest.mark.parametrize("seed", range(3))
def test_gem_step_equals_independent_dual_solve_of_per_task_gradients(seed):
    """The whole update: the step taken is lr times the nnls solution of the dual on per-task autograd gradients."""
    buf = make_buffer(rows(0, 20, seed=seed), rows(1, 15, seed=seed + 10), rows(2, 3, seed=seed + 20),
                      rows(3, 25, seed=seed + 30))
    net = PolicyNet(FEAT)
    ref_net = copy.deepcopy(net)
    cur = buf.entries(tasks=[3])
    params = list(ref_net.parameters())
    g = torch.cat([x.reshape(-1) for x in torch.autograd.grad(
        torch.nn.functional.cross_entropy(ref_net(cur["features"]), cur["action"]), params)])
    mem = [buf.entries(tasks=[k]) for k in (0, 1, 2)]
    G = per_task_autograd(ref_net, torch.cat([m["features"] for m in mem]), torch.cat([m["action"] for m in mem]),
                          [m.batch_size[0] for m in mem])
    gem = make_method("gem", net, lr=0.1, memory_strength=0.5, eps=1e-3)
    before = params_of(net)
    stats = gem.update(3, buf)
    if (G @ g < 0).any():
        expected, _ = reference_dual(g.double().numpy(), G.double().numpy(), 0.5, 1e-3)
        assert stats["projections"] == 1
    else:
        expected = g.double().numpy()
        assert stats["projections"] == 0
    np.testing.assert_allclose((before - params_of(net)).double().numpy() / 0.1, expected, atol=1e-5, rtol=0)


def test_past_memories_are_read_once_per_update_and_never_reused_stale():
    buf = make_buffer(rows(0, 6, seed=1), rows(1, 5, seed=2))
    gem = make_method("gem", mlp(), steps=3)
    gem.update(1, buf)
    snap = gem._past
    assert snap.tasks == [0] and snap.matches(buf, 1, 0) and not snap.matches(buf, 1, 1)
    assert not snap.matches(buf, 0, 0) and not snap.matches(make_buffer(rows(0, 6, seed=1)), 1, 0)
    features, actions, sizes = snap.grouped()
    assert sizes == [6] and torch.equal(features, buf.entries(tasks=[0])["features"])
    buf.extend(rows(2, 7, seed=3))                                # the buffer changes after the update
    past, G = gem.memory_gradients(1, buf)                        # a direct call reads it afresh
    assert past == [0, 2] and G.shape[0] == 2
    memories = PastMemories(buf, 1, update=5)
    assert memories.tasks == [0, 2] and memories.entries.batch_size[0] == 13
    assert isinstance(gem, GEM)


# ---------------------------------------------------------------- EWC

def test_ewc_penalty_hand_numbers():
    theta = [torch.tensor([1.0, 2.0]), torch.tensor([[0.5]])]
    anchor = [torch.tensor([0.0, 0.0]), torch.tensor([[0.5]])]
    fisher = [torch.tensor([0.5, 2.0]), torch.tensor([[3.0]])]
    assert float(ewc_penalty(anchor, fisher, anchor, 2.0)) == 0.0
    # (2/2) * (0.5 * 1 + 2.0 * 4 + 3.0 * 0) = 8.5
    assert float(ewc_penalty(theta, fisher, anchor, 2.0)) == pytest.approx(8.5)
    # twice the distance -> 4 x; twice the Fisher -> 2 x
    far = [2 * theta[0], theta[1]]
    assert float(ewc_penalty(far, fisher, anchor, 2.0)) == pytest.approx(34.0)
    assert float(ewc_penalty(theta, [2 * f for f in fisher], anchor, 2.0)) == pytest.approx(17.0)


def test_fisher_is_mean_of_squared_per_sample_gradients_hand_numbers():
    net = torch.nn.Linear(2, 2)
    with torch.no_grad():
        net.weight.zero_()
        net.bias.zero_()
    x = torch.tensor([[1.0, 2.0], [0.0, 1.0], [3.0, 0.0]])
    a = torch.tensor([0, 0, 1])
    fw, fb = diagonal_fisher(net, x, a)
    # p = (0.5, 0.5); d log p_a / d z_j = 1[j=a] - 0.5 = +-0.5; d/dW_jk = (1[j=a] - 0.5) x_k
    # mean of squares: W_jk = 0.25 * mean_i x_ik^2 = (0.25 * 10/3, 0.25 * 5/3); b_j = 0.25
    torch.testing.assert_close(fw, torch.tensor([[10 / 12, 5 / 12], [10 / 12, 5 / 12]]))
    torch.testing.assert_close(fb, torch.tensor([0.25, 0.25]))
    # the squared MEAN gradient (the GEM repository's slip) would give b_0 = (1/6)^2: not what we compute
    assert float(fb[0]) != pytest.approx(1 / 36)


def test_fisher_matches_closed_form_at_random_weights():
    torch.manual_seed(5)
    net = torch.nn.Linear(2, 2)
    x = torch.tensor([[1.0, -2.0], [0.3, 1.0], [3.0, 0.5]])
    a = torch.tensor([1, 0, 1])
    with torch.no_grad():
        p = torch.softmax(net(x), -1)
    d = torch.nn.functional.one_hot(a, 2).float() - p                    # (n, 2)
    fw_ref = (d[:, :, None] ** 2 * x[:, None, :] ** 2).mean(0)
    fb_ref = (d ** 2).mean(0)
    fw, fb = diagonal_fisher(net, x, a)
    torch.testing.assert_close(fw, fw_ref)
    torch.testing.assert_close(fb, fb_ref)


def test_ewc_method_penalises_other_tasks_only_and_online_accumulates():
    buf = make_buffer(rows(0, 5, seed=1), rows(1, 5, seed=2))
    net = mlp()
    m = make_method("ewc", net, lr=0.1, ewc_lambda=10.0)
    m.after_task(0, buf)
    assert m.loss_penalty(1, buf).item() == 0.0                        # at the anchor
    with torch.no_grad():
        for p in net.parameters():
            p.add_(0.1)
    expected = 5.0 * sum(float((f * 0.01).sum()) for f in m.fishers[0])
    assert m.loss_penalty(1, buf).item() == pytest.approx(expected, rel=1e-5)
    assert expected > 0
    assert m.loss_penalty(0, buf).item() == 0.0                        # not held to its own anchor
    stats = m.update(1, buf)
    assert stats["penalty"] == pytest.approx(expected, rel=1e-5)

    on = EWC(mlp(), ewc_lambda=1.0, online=True, gamma=0.5)
    on.after_task(0, buf)
    f0 = [f.clone() for f in on.fishers[-1]]
    on.after_task(1, buf)
    f1 = diagonal_fisher(on.net, buf.entries(tasks=[1])["features"], buf.entries(tasks=[1])["action"])
    for got, a, b in zip(on.fishers[-1], f0, f1, strict=True):
        torch.testing.assert_close(got, 0.5 * a + b)
    assert list(on.fishers) == [-1] and on.anchor_task == 1


# ---------------------------------------------------------------- A-GEM

def test_project_agem_closed_form():
    g, ok = project_agem(torch.tensor([1.0, 0.0]), torch.tensor([-1.0, 1.0]))
    assert ok
    torch.testing.assert_close(g, torch.tensor([0.5, 0.5]))                 # (1,0) - (-1/2)(-1,1)
    assert float(torch.dot(g, torch.tensor([-1.0, 1.0]))) == pytest.approx(0.0)
    g0 = torch.tensor([1.0, 1.0])
    g, ok = project_agem(g0, torch.tensor([1.0, -0.5]))
    assert not ok and torch.equal(g, g0)
    g, ok = project_agem(g0, torch.zeros(2))
    assert not ok and torch.equal(g, g0)


def test_agem_update_uses_reference_gradient_of_past_entries():
    x = rows(0, 6, action=0, seed=3)
    cur = x.clone()
    cur["task"] = torch.full((6,), 1)
    cur["action"] = torch.full((6,), 1)
    buf = make_buffer(x, cur)
    net = linear_net()
    ref = make_method("finetune", copy.deepcopy(net))
    g = ref.grad_of(buf.entries(tasks=[1]))
    g_ref = ref.grad_of(buf.entries(tasks=[0]))
    before = params_of(net)
    m = make_method("agem", net, lr=0.1, sample_size=256)
    stats = m.update(1, buf)
    expected, projected = project_agem(g, g_ref)
    assert projected and stats["projections"] == 1
    torch.testing.assert_close(params_of(net), before - 0.1 * expected, atol=1e-6, rtol=0)


# ---------------------------------------------------------------- which entries each method reads

def sgd_step(net, entries, lr):
    net = copy.deepcopy(net)
    loss = torch.nn.functional.cross_entropy(net(entries["features"]), entries["action"])
    loss.backward()
    with torch.no_grad():
        for p in net.parameters():
            p -= lr * p.grad
    return params_of(net)


def test_finetune_reads_only_current_task_and_er_reads_all():
    t0, t1, t2 = rows(0, 7, seed=1), rows(1, 5, seed=2), rows(2, 4, seed=3)
    full = make_buffer(t0, t1, t2)
    net0 = mlp()

    ft = make_method("finetune", copy.deepcopy(net0), lr=0.5)
    stats = ft.update(1, full)
    assert stats["entries"] == 5 and stats["tasks"] == 1
    torch.testing.assert_close(params_of(ft.net), sgd_step(net0, full.entries(tasks=[1]), 0.5))

    er = make_method("er", copy.deepcopy(net0), lr=0.5)
    stats = er.update(1, full)
    assert stats["entries"] == 16 and stats["tasks"] == 3
    torch.testing.assert_close(params_of(er.net), sgd_step(net0, full.entries(), 0.5))
    assert not torch.allclose(params_of(er.net), params_of(ft.net))


def test_joint_trains_on_every_pair_offered_and_refuses_a_bounded_buffer():
    first = rows(0, 4, seed=1)
    first["B"] = torch.full((4,), 5.0)
    second = rows(1, 4, seed=2)
    second["B"] = torch.full((4,), -1.0)
    bounded = SharedBuffer(capacity=4, feature_dim=FEAT, headroom=4)
    unbounded = SharedBuffer(capacity=None, feature_dim=FEAT, headroom=4)
    for buf in (bounded, unbounded):
        buf.extend(first)
        buf.shrink()
        buf.extend(second)
        buf.shrink()                                # rule b: the bounded buffer ejects all of task 0
    assert bounded.tasks_present() == [1] and unbounded.kept_per_task() == [4, 4]
    assert make_method("er", mlp()).update(1, bounded)["entries"] == 4
    j = make_method("joint", mlp(), lr=0.1)
    with pytest.raises(ValueError, match=r"joint trains on every pair .* capacity=4 entries; make it with "
                                         r"capacity=None \(unbounded"):
        j.update(1, bounded)
    stats = j.update(1, unbounded)
    assert stats["entries"] == 8 and stats["tasks"] == 2


# ---------------------------------------------------------------- checkpoints

EXTRA = {"gem": {}, "finetune": {}, "ewc": {"ewc_lambda": 5.0}, "ewc_online": {"ewc_lambda": 5.0, "gamma": 0.9},
         "agem": {"sample_size": 4}, "er": {}, "joint": {}, "single": {},
         "derpp": {"alpha": 0.3, "beta": 0.5, "memory_batch": 3}, "gdumb": {"fit_steps": 4},
         "lwf": {"lwf_lambda": 2.0, "temperature": 3.0}}


def with_logits(td: TensorDict, seed: int) -> TensorDict:
    """``td`` with stored logits (as the trainer gives a method with stores_logits)."""
    td.set("logits", torch.randn(td.batch_size[0], NUM_ACTIONS, generator=torch.Generator().manual_seed(seed)))
    return td


@pytest.mark.parametrize("name", sorted(METHODS))
def test_state_dict_round_trip_gives_identical_next_update(name):
    assert set(EXTRA) == set(METHODS)
    parts = [rows(0, 9, seed=1), rows(1, 9, seed=2), rows(2, 6, seed=4)]
    if name == "derpp":
        buf = SharedBuffer(capacity=300, feature_dim=FEAT, headroom=200, logits_dim=NUM_ACTIONS)
        for i, p in enumerate(parts):
            buf.extend(with_logits(p, i))
    else:
        buf = make_buffer(*parts, capacity=None if name == "joint" else 300)
    kwargs = dict(lr=0.05, steps=3, batch_size=4, seed=7, optimizer="adam", **EXTRA[name])
    a = make_method(name, mlp(0), **kwargs)
    a.before_task(0, buf)
    a.update(0, buf)
    a.after_task(0, buf)
    a.before_task(1, buf)
    a.update(1, buf)
    blob = io.BytesIO()
    torch.save(a.state_dict(), blob)
    blob.seek(0)
    b = make_method(name, mlp(1), **kwargs)             # different init: everything must come from the state
    b.load_state_dict(torch.load(blob, weights_only=True))
    sa, sb = a.update(1, buf), b.update(1, buf)
    assert torch.equal(params_of(a.net), params_of(b.net))
    assert {k: v for k, v in sa.items() if v == v} == {k: v for k, v in sb.items() if v == v}
    a.before_test(buf)  # gdumb's fit (a no-op for the others)
    b.before_test(buf)
    assert torch.equal(params_of(a.net), params_of(b.net))
    a.after_task(1, buf)
    b.after_task(1, buf)
    sa, sb = a.update(2, buf), b.update(2, buf)
    assert torch.equal(params_of(a.net), params_of(b.net))


def test_load_state_dict_of_another_method_is_refused():
    sd = make_method("gem", mlp()).state_dict()
    with pytest.raises(ValueError, match="'gem'.*'er'"):
        make_method("er", mlp()).load_state_dict(sd)


# ---------------------------------------------------------------- errors

class NaNSwitch(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.inner = mlp()
        self.poison = False

    def forward(self, x):
        out = self.inner(x)
        return out * float("nan") if self.poison else out


@pytest.mark.parametrize("name", ["finetune", "gem", "ewc", "agem", "er", "joint"])
def test_nan_loss_raises_and_leaves_parameters_unchanged(name):
    buf = make_buffer(rows(0, 5, seed=1), rows(1, 5, seed=2), capacity=None if name == "joint" else 300)
    net = NaNSwitch()
    m = make_method(name, net, lr=0.1, optimizer="adam")
    m.update(1, buf)
    before = params_of(net)
    opt_before = copy.deepcopy(m.optimizer.state_dict())
    net.poison = True
    with pytest.raises(NonFiniteLossError, match=rf"method '{name}', task 1, update 1, step 0: loss is nan"):
        m.update(1, buf)
    assert torch.equal(params_of(net), before)
    assert m.optimizer.state_dict()["state"][0]["step"] == opt_before["state"][0]["step"]


def test_a_loss_above_max_loss_raises_diverged_naming_task_update_step_and_loss():
    buf = make_buffer(rows(0, 5, seed=1), rows(1, 5, seed=2))
    net = mlp()
    with torch.no_grad():                           # logits scaled by 1e4: the cross-entropy is about 1e4
        net[-1].weight.mul_(1e4)
        net[-1].bias.mul_(1e4)
        ce = float(F.cross_entropy(net(buf.entries(tasks=[1])["features"]), buf.entries(tasks=[1])["action"]))
    assert 1e3 < ce < 1e6
    assert make_method("finetune", copy.deepcopy(net), lr=1e-9, max_loss=1e6).update(1, buf)["loss"] == \
        pytest.approx(ce, rel=1e-4)                 # under the default bound: a step like any other
    m = make_method("finetune", net, lr=0.1, max_loss=1e3)
    before = params_of(net)
    with pytest.raises(DivergedError, match=rf"method 'finetune', task 1, update 0, step 0: loss {ce:.4g} "
                                            r"\(cross-entropy .*, penalty 0\) is above max_loss 1000; no step taken") as e:
        m.update(1, buf)
    assert not isinstance(e.value, NonFiniteLossError)
    assert (e.value.task, e.value.update, e.value.step, e.value.bound) == (1, 0, 0, 1e3)
    assert e.value.loss == pytest.approx(ce, rel=1e-6)
    assert torch.equal(params_of(net), before)


@pytest.mark.parametrize("bad", [0, -1.0, float("inf"), float("nan")])
def test_max_loss_must_be_positive_and_finite(bad):
    with pytest.raises(ValueError, match=rf"max_loss={bad!r}: expected a positive finite loss bound"):
        make_method("finetune", mlp(), max_loss=bad)


def test_nan_penalty_raises():
    buf = make_buffer(rows(0, 5, seed=1), rows(1, 5, seed=2))
    m = make_method("ewc", mlp())
    m.after_task(0, buf)
    m.fishers[0][0][0, 0] = float("nan")
    before = params_of(m.net)
    with pytest.raises(NonFiniteLossError, match="method 'ewc', task 1.*penalty nan"):
        m.update(1, buf)
    assert torch.equal(params_of(m.net), before)


def test_make_method_errors():
    with pytest.raises(ValueError, match=r"unknown method 'gemm'; expected one of \['agem', 'derpp', 'er', "):
        make_method("gemm", mlp())
    with pytest.raises(ValueError, match=r"'finetune' got unknown argument\(s\) \['memory_strength'\]"):
        make_method("finetune", mlp(), memory_strength=0.5)
    with pytest.raises(ValueError, match="lr=-1"):
        make_method("gem", mlp(), lr=-1)
    with pytest.raises(ValueError, match="outputs; build pi_theta with NUM_ACTIONS"):
        make_method("finetune", torch.nn.Linear(FEAT, 4)).update(0, make_buffer(rows(0, 20, seed=0)))


def test_flat_grad_zero_for_unused_parameters():
    net = torch.nn.Linear(2, 2)
    assert torch.equal(flat_grad(list(net.parameters())), torch.zeros(6))
