"""GEM and A-GEM keep their guarantee on the PARAMETER CHANGE under Adam and under SGD.

For one update step from theta_old, every past task's gradient g_k is computed here
independently (plain ``torch.autograd.grad`` of the mean cross-entropy on that task's
entries), and the change d = theta_old - theta_new must satisfy g_k . d >= -tol_k.

The tolerance, from the QP: the step QP (margin 0 under Adam; the gradient QP under SGD,
scaled by lr) has KKT conditions G d~ = lambda - eps v with lambda >= 0 and v >= 0 its dual
solution, so g_k . d~ >= -eps v_k (exactly >= 0 when eps = 0). v is solved here
independently (non-negative least squares, :func:`dual`). On top of that, float32: writing
theta_new rounds each coordinate by at most 2^-24 |theta_new_i|, and the method's rows of G
(batched, :mod:`llftc_bench.methods.gradients`) agree with autograd's to about 1e-6 relative
(``test_group_gradients_equal_per_task_autograd``): :func:`rounding`.
"""
from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from scipy.optimize import nnls
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.methods import agem as agem_module
from llftc_bench.methods import gem as gem_module
from llftc_bench.methods import make_method
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS

FEAT = 3
LR = 0.01


def task_rows(task: int, n: int, actions: list[int], seed: int) -> TensorDict:
    gen = torch.Generator().manual_seed(seed)
    return TensorDict({
        "features": torch.randn(n, FEAT, generator=gen),
        "action": torch.tensor([actions[i % len(actions)] for i in range(n)]),
        "object": torch.full((n,), -1), "B": torch.randn(n, generator=gen),
        "task": torch.full((n,), task), "epoch": torch.zeros(n, dtype=torch.int64),
        "episode": torch.zeros(n, dtype=torch.int64)}, batch_size=[n])


def conflicting_buffer(seed: int) -> SharedBuffer:
    """Three past tasks (0, 1, 2) that want actions 0, 1, 2 and a current task 3 that wants 3 and 4,
    all on features from the same distribution: the current gradient conflicts with the past ones."""
    buf = SharedBuffer(capacity=300, feature_dim=FEAT, headroom=200)
    for k, acts in enumerate([[0], [1], [2, 0]]):
        buf.extend(task_rows(k, 12, acts, seed * 10 + k))
    buf.extend(task_rows(3, 12, [3, 4], seed * 10 + 3))
    return buf


def net(seed: int) -> torch.nn.Module:
    torch.manual_seed(seed)
    return torch.nn.Sequential(torch.nn.Linear(FEAT, 8), torch.nn.Tanh(), torch.nn.Linear(8, NUM_ACTIONS))


def flat(net: torch.nn.Module) -> torch.Tensor:
    return torch.cat([p.detach().reshape(-1) for p in net.parameters()]).double()


def autograd_grad(net: torch.nn.Module, entries: TensorDict) -> torch.Tensor:
    """The independent reference: one autograd call on the mean cross-entropy of ``entries``."""
    loss = F.cross_entropy(net(entries["features"]), entries["action"])
    return torch.cat([g.reshape(-1) for g in torch.autograd.grad(loss, list(net.parameters()))]).double()


def dual(g: np.ndarray, G: np.ndarray, margin: float, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """GEM's dual solved independently of quadprog: v = margin + u, u >= 0 the non-negative least
    squares solution of ||A u - c|| with A = [G^T; sqrt(eps) I], c = [-(g + G^T m); -sqrt(eps) m].
    Returns (g~ = g + G^T v, v); g itself and v = 0 when nothing conflicts."""
    if (G @ g >= 0).all():
        return g, np.zeros(G.shape[0])
    t = G.shape[0]
    m = np.full(t, margin)
    A = np.vstack([G.T, np.sqrt(eps) * np.eye(t)])
    c = np.concatenate([-(g + G.T @ m), -np.sqrt(eps) * m])
    u, _ = nnls(A, c, maxiter=10_000)
    return g + G.T @ (m + u), m + u


def adam_first_step(g: np.ndarray) -> np.ndarray:
    """torch.optim.Adam's first step from fresh moments, by its formula: lr * m^ / (sqrt(v^) + 1e-8), m^ = g, v^ = g^2."""
    return LR * g / (np.abs(g) + 1e-8)


def rounding(g_k: np.ndarray, theta_new: np.ndarray, d: np.ndarray) -> float:
    """float32 slack: the write of theta_new (2^-24 relative per coordinate) and the 1e-6 agreement of G's rows."""
    return float(np.abs(g_k) @ np.abs(theta_new) * 2.0 ** -24 + 1e-6 * np.linalg.norm(g_k) * np.linalg.norm(d))


def one_gem_step(seed: int, optimizer: str, eps: float, margin: float):
    buf = conflicting_buffer(seed)
    m = make_method("gem", net(seed), lr=LR, steps=1, optimizer=optimizer, memory_strength=margin, eps=eps)
    before = flat(m.net)
    ref = net(seed)
    g = autograd_grad(ref, buf.entries(tasks=[3])).numpy()
    G = torch.stack([autograd_grad(ref, buf.entries(tasks=[k])) for k in (0, 1, 2)]).numpy()
    stats = m.update(3, buf)
    return m, stats, before.numpy(), flat(m.net).numpy(), g, G


def warmed_up(name: str, seed: int, **kwargs):
    """A method whose Adam moments come from 5 steps on task 3 alone (no past task, nothing projected), and the
    buffer with the past tasks: the setting of a run, where Adam's momentum points where the past gradients did not."""
    alone = SharedBuffer(capacity=300, feature_dim=FEAT, headroom=200)
    alone.extend(task_rows(3, 12, [3, 4], seed * 10 + 3))
    m = make_method(name, net(seed), lr=LR, steps=1, optimizer="adam", **kwargs)
    for _ in range(5):
        m.update(3, alone)
    return m, conflicting_buffer(seed)


def worst_margins(m, buf: SharedBuffer, past: list[list[int]], updates: int = 5) -> list[float]:
    """Per update (one step each): min over the constraints of g_k . d + rounding, g_k by autograd at theta_old."""
    out = []
    for _ in range(updates):
        ref = net(0)
        ref.load_state_dict(m.net.state_dict())
        G = torch.stack([autograd_grad(ref, buf.entries(tasks=tasks)) for tasks in past]).numpy()
        before = flat(m.net).numpy()
        m.update(3, buf)
        after = flat(m.net).numpy()
        d = before - after
        out.append(min(G[k] @ d + rounding(G[k], after, d) for k in range(len(past))))
    return out


# margin 0: with the reference's 0.5, Adam's first step of this instance happens to keep the constraints
# (the margin tilts g~ well into the cone); at margin 0 g~ lies on the cone's boundary and Adam's step leaves it
GEM_SEEDS = [3, 10, 18]
EACH_TASK = [[0], [1], [2]]


@pytest.mark.parametrize("seed", GEM_SEEDS)
@pytest.mark.parametrize("eps", [1e-3, 0.0])
def test_gem_adam_step_keeps_every_past_task_constraint(seed, eps):
    m, stats, before, after, g, G = one_gem_step(seed, "adam", eps, margin=0.0)
    assert (G @ g < 0).any() and stats["projections"] == 1 and stats["fallbacks"] == 0
    g_tilde, _ = dual(g, G, 0.0, eps)
    old_d = adam_first_step(g_tilde)                       # what Adam stepped before the step projection
    d_tilde, v = dual(old_d, G, 0.0, eps)                  # the step projection, solved independently
    d = before - after
    for k in range(3):
        tol = eps * v[k] + rounding(G[k], after, d)
        assert G[k] @ d >= -tol, f"task {k}: g_k . d = {G[k] @ d} < -{tol}"
    # the old behaviour: Adam's step of the projected gradient breaks a constraint by more than tol
    assert min(G[k] @ old_d + eps * v[k] + rounding(G[k], after, old_d) for k in range(3)) < 0
    assert stats["step_projections"] == 1 and m.total_step_projections == 1
    np.testing.assert_allclose(d, d_tilde, atol=1e-6, rtol=0)  # and the step is the independent one


@pytest.mark.parametrize("seed", GEM_SEEDS)
def test_gem_without_the_step_projection_would_break_the_constraint_under_adam(seed, monkeypatch):
    """The same update with the step projection switched off: the test above would fail on it."""
    monkeypatch.setattr(gem_module, "reproject_step", lambda params, before, project: False)
    _, stats, before, after, g, G = one_gem_step(seed, "adam", 1e-3, margin=0.0)
    d = before - after
    _, v = dual(adam_first_step(dual(g, G, 0.0, 1e-3)[0]), G, 0.0, 1e-3)
    assert any(G[k] @ d < -(1e-3 * v[k] + rounding(G[k], after, d)) for k in range(3))


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("eps", [1e-3, 0.0])
def test_gem_sgd_step_keeps_the_constraints_and_never_reprojects(seed, eps, monkeypatch):
    def refuse(*args):
        raise AssertionError("SGD must not re-project its step: it is the gradient projection already")

    monkeypatch.setattr(gem_module, "reproject_step", refuse)
    m, stats, before, after, g, G = one_gem_step(seed, "sgd", eps, margin=0.5)
    assert stats["projections"] == 1 and "step_projections" not in stats
    g_tilde, v = dual(g, G, 0.5, eps)
    d = before - after
    np.testing.assert_allclose(d, LR * g_tilde, atol=1e-6, rtol=0)
    for k in range(3):
        assert G[k] @ d >= -(LR * eps * v[k] + rounding(G[k], after, d))


@pytest.mark.parametrize("seed", [1, 3])
def test_gem_adam_keeps_the_constraints_with_warm_moments(seed, monkeypatch):
    """eps = 0 (tol = rounding only), every step of 5 checked against the G of its own theta_old."""
    m, buf = warmed_up("gem", seed, memory_strength=0.0, eps=0.0)
    assert min(worst_margins(m, buf, EACH_TASK)) >= 0
    assert m.total_step_projections >= 1
    monkeypatch.setattr(gem_module, "reproject_step", lambda params, before, project: False)
    m, buf = warmed_up("gem", seed, memory_strength=0.0, eps=0.0)
    assert min(worst_margins(m, buf, EACH_TASK)) < 0        # the old behaviour


def one_agem_step(seed: int, optimizer: str):
    buf = conflicting_buffer(seed)
    m = make_method("agem", net(seed), lr=LR, steps=1, optimizer=optimizer, sample_size=256)
    before = flat(m.net)
    ref = net(seed)
    g = autograd_grad(ref, buf.entries(tasks=[3])).numpy()
    g_ref = autograd_grad(ref, buf.entries(tasks=[0, 1, 2])).numpy()   # 36 <= 256 entries: the whole memory
    stats = m.update(3, buf)
    return stats, before.numpy(), flat(m.net).numpy(), g, g_ref


@pytest.mark.parametrize("optimizer", ["adam", "sgd"])
def test_agem_step_keeps_the_reference_constraint(optimizer):
    stats, before, after, g, g_ref = one_agem_step(10, optimizer)
    assert g @ g_ref < 0 and stats["projections"] == 1
    d = before - after
    assert g_ref @ d >= -rounding(g_ref, after, d)
    g_tilde = g - (g @ g_ref) / (g_ref @ g_ref) * g_ref
    if optimizer == "sgd":
        assert "step_projections" not in stats
        np.testing.assert_allclose(d, LR * g_tilde, atol=1e-6, rtol=0)
    else:
        old_d = adam_first_step(g_tilde)
        assert g_ref @ old_d < -rounding(g_ref, after, old_d)          # the old behaviour broke it
        assert stats["step_projections"] == 1
        np.testing.assert_allclose(d, old_d - (old_d @ g_ref) / (g_ref @ g_ref) * g_ref, atol=1e-6, rtol=0)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_agem_adam_keeps_the_constraint_with_warm_moments(seed, monkeypatch):
    m, buf = warmed_up("agem", seed, sample_size=256)
    assert min(worst_margins(m, buf, [[0, 1, 2]])) >= 0
    assert m.total_step_projections >= 1
    monkeypatch.setattr(agem_module, "reproject_step", lambda params, before, project: False)
    m, buf = warmed_up("agem", seed, sample_size=256)
    assert min(worst_margins(m, buf, [[0, 1, 2]])) < 0      # the old behaviour
