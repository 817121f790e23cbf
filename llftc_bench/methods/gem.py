"""GEM (Lopez-Paz and Ranzato, NeurIPS 2017, "Gradient Episodic Memory for Continual Learning").

The current task's entries give the loss and its gradient g. Every OTHER task present in
the shared buffer is a past task k whose entries are its episodic memory M_k; g_k is the
cross-entropy gradient on all of M_k at the current parameters (rows of G, t x p). If some
g . g_k < 0 the step uses g~ = G^T v + g with v the solution of the dual QP (as in the
reference code, ``quadprog.solve_qp``)::

    min_v 1/2 v^T (G G^T + eps I) v + (G g)^T v    s.t.  v >= margin

``margin`` is the memory strength (paper Table 1 and the reference runs: 0.5), ``eps`` = 1e-3
the reference's regularisation of the often singular G G^T. What the margin means: with
v = margin + u, u >= 0, and eps = 0, this is exactly GEM's projection of the shifted gradient
g' = g + margin * sum_k g_k onto the cone {z : G z >= 0}, i.e. the primal
``min_z 1/2 ||z - g'||^2 s.t. G z >= 0``; so every solved step adds at least margin * g_k
of every past task. With eps > 0 the constraints hold up to -eps * v_k.

The guarantee is about the PARAMETER CHANGE d = theta_old - theta_new of every optimizer
step (theta_old: the parameters at which G and g were computed): g_k . d >= -tol for every
past task k, i.e. no past task's loss grows to first order.

- Plain SGD (``optimizer="sgd"``): d = lr * g~, so the gradient projection is the step
  projection; g_k . d >= -lr * eps * v_k (v the dual solution above, v_k >= margin), up to the
  float32 rounding of writing the parameters. Nothing else is done, so SGD runs are what
  they were before the step projection existed.
- Any other optimizer (Adam): its step is not a multiple of g~ (Adam divides by its
  per-coordinate second moment), so after the step the actual change d is checked against
  the same rows G; if some g_k . d < 0, d is projected by the same QP, :func:`project_gem`
  (d, G, margin=0, eps) ("projected Adam"), and theta = theta_old - d~. Then g_k . d~ >= -eps *
  v'_k (v' >= 0 the step QP's dual: the KKT conditions give G d~ = lambda - eps v' with
  lambda >= 0), again up to the float32 rounding of the write; with eps = 0 it is exact up
  to that rounding. The margin is 0 here because it is in gradient units: d has the scale
  of lr, and a margin of 0.5 would add 0.5 g_k to a step of size ~lr. The memory strength
  still acts: the gradient Adam is fed is the margin-projected g~. Adam's moments are left
  as they are (they saw g~, not the re-projected step); counted as ``step_projections``
  (and a failed step solve, which falls back as below, as ``step_fallbacks``).
- A failed solve (below) guarantees only the mean: g_ref . d >= 0 for g_ref = mean_k g_k.

A failed solve (quadprog's "constraints are inconsistent" / "not positive definite", or a
non-finite result) does not crash: the step falls back to A-GEM's projection against
g_ref = mean_k g_k (the gradient of the mean of the past tasks' losses), and the fallback is
counted (``fallbacks`` in the stats, ``total_fallbacks`` in the state).

Departures from the reference: memories are the past tasks' entries of the one shared
buffer (the paper's design; which entries it keeps is the buffer's selection rule, per-task
rings like the reference's with ``buffer.selection: ring``), so a task may have no memory
left (it then imposes no constraint); g_k uses all of M_k by default, or, with
``memory_batch=k``, at most k entries of M_k drawn anew at every step (uniformly without
replacement by the method's seeded generator), a minibatch estimate of g_k; "past" means
every task present other than the current one (cyclic protocol).

Cost: the memories are read from the buffer once per update (:mod:`.memories`); g and all
rows of G come from one forward over the current batch and the memories together and one
backward (:mod:`.fused`, :mod:`.gradients`), equal to one backward per task; the QP is solved
only on a step where some g . g_k < 0.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import quadprog
import torch

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.methods.agem import project_agem
from llftc_bench.methods.base import flat_params, reproject_step
from llftc_bench.methods.fused import FusedMethod
from llftc_bench.methods.hyperparameters import GEMConfig
from llftc_bench.methods.memories import PastMemories


def project_gem(g: torch.Tensor, G: torch.Tensor, margin: float = 0.5, eps: float = 1e-3
                ) -> tuple[torch.Tensor, bool]:
    """GEM's projection of flat gradient ``g`` (p,) against past-task gradients ``G`` (t, p).

    Returns ``(g_tilde, ok)``: ``g`` itself if no row conflicts (G g >= 0); else
    ``G^T v + g`` from the dual QP (see the module docstring), solved in float64 with
    quadprog. ``ok`` is False when the solve failed and A-GEM's projection against the
    mean row was used instead. Pure: no state, no side effects.
    """
    if G.dim() != 2 or G.shape[1] != g.shape[0]:
        raise ValueError(f"project_gem: G has shape {tuple(G.shape)}, g has {tuple(g.shape)}: expected G (t, p) "
                         "with p = len(g)")
    if G.shape[0] == 0 or bool((G @ g >= 0).all()):
        return g, True
    return _solve(g, G, margin, eps)


def _solve(g: torch.Tensor, G: torch.Tensor, margin: float, eps: float) -> tuple[torch.Tensor, bool]:
    """:func:`project_gem` past its check, for a caller that has found a conflict already."""
    mem = G.detach().double().cpu().numpy()
    grad = g.detach().double().cpu().numpy()
    t = mem.shape[0]
    P = mem @ mem.T
    P = 0.5 * (P + P.T) + eps * np.eye(t)
    q = -(mem @ grad)                        # quadprog minimises 1/2 v^T P v - q^T v
    C = np.eye(t)                            # subject to C^T v >= b
    b = np.full(t, float(margin))
    try:
        v = quadprog.solve_qp(P, q, C, b)[0]
        if not np.all(np.isfinite(v)):
            raise ValueError("non-finite dual solution")
    except ValueError:                       # quadprog reports every failure as ValueError
        g_tilde, _ = project_agem(g, G.mean(dim=0))
        return g_tilde, False
    g_tilde = torch.from_numpy(v @ mem + grad).to(dtype=g.dtype, device=g.device)
    return g_tilde, True


class GEM(FusedMethod):
    """GEM over the shared buffer; ``memory_strength`` = the QP margin (paper: 0.5), ``eps`` = 1e-3,
    ``memory_batch`` = entries of each memory per step (None: all)."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'Lopez-Paz and Ranzato, NeurIPS 2017, "Gradient Episodic Memory for Continual Learning" (the paper\'s learner: LLfTC is GEM on pi\'s successes)'
    trains_on = "the current task's entries; the step is projected by GEM's dual QP so that no past task's memory loss grows to first order (each past task's memory is its entries of the shared buffer, all of them or `gem.memory_batch` per step); a failed QP solve falls back to A-GEM's projection and is counted"

    name = "gem"
    config_section = "gem"
    config = GEMConfig

    def __init__(self, net: torch.nn.Module, *, memory_strength: float = 0.5, eps: float = 1e-3,
                 memory_batch: int | None = None, **base: Any) -> None:
        super().__init__(net, **base)
        if memory_batch is not None and (isinstance(memory_batch, bool) or not isinstance(memory_batch, int)
                                         or memory_batch < 1):
            raise ValueError(f"memory_batch={memory_batch!r}: expected an int >= 1, or None for all of each memory")
        self.memory_batch = memory_batch
        if not memory_strength >= 0:
            raise ValueError(f"memory_strength={memory_strength!r}: expected >= 0 (paper: 0.5)")
        if not eps >= 0:
            raise ValueError(f"eps={eps!r}: expected >= 0 (reference: 1e-3)")
        self.memory_strength = float(memory_strength)
        self.eps = float(eps)
        self.total_projections = 0
        self.total_fallbacks = 0
        self.total_step_projections = 0
        self.total_step_fallbacks = 0

    _step: tuple[torch.Tensor, torch.Tensor] | None = None    # (theta_old, G) of the step in progress

    @property
    def projects_steps(self) -> bool:
        """True when the parameter change is re-projected after the step: any optimizer but plain SGD."""
        return self.optimizer_name != "sgd"

    def memory_rows(self, past: PastMemories) -> tuple[torch.Tensor, torch.Tensor, list[int]]:
        """One group per past task: all of its entries, or ``memory_batch`` of them drawn anew."""
        return past.grouped() if self.memory_batch is None else past.sampled(self.memory_batch, self.generator)

    def memory_gradients(self, task: int, buffer: SharedBuffer) -> tuple[list[int], torch.Tensor]:
        """The past tasks and G: row i the cross-entropy gradient on past task i's memory, taken now."""
        past = self.past_memories(task, buffer)
        if not past.tasks:
            return [], torch.zeros(0, self.group_gradients.numel)
        return past.tasks, self.group_gradients(*self.memory_rows(past))

    def after_backward(self, task: int, buffer: SharedBuffer) -> dict[str, float]:
        self._step = None
        memories, G = self.step_gradients(task, buffer)
        past = memories.tasks
        if not past:
            return {"past_tasks": 0.0, "projections": 0.0, "fallbacks": 0.0}
        if self.projects_steps:
            self._step = (flat_params(self.params), G.detach())
        g = self.current_gradient()
        conflict = bool((G @ g < 0).any())
        ok = True
        if conflict:                             # project_gem's own check is this one: go straight to its solve
            g_tilde, ok = _solve(g, G, self.memory_strength, self.eps)
            self.write_gradient(g_tilde)
            self.total_projections += 1
            self.total_fallbacks += int(not ok)
        return {"past_tasks": float(len(past)), "projections": float(conflict), "fallbacks": float(not ok)}

    def after_step(self, task: int, buffer: SharedBuffer) -> dict[str, float] | None:
        """Under any optimizer but SGD: project the step's parameter change against G (the module docstring)."""
        if self._step is None:
            return {"step_projections": 0.0} if self.projects_steps else None
        before, G = self._step
        self._step = None
        G64 = G.double()
        failed = False

        def project(d: torch.Tensor) -> tuple[torch.Tensor, bool]:
            nonlocal failed
            if not bool((G64 @ d < 0).any()):
                return d, False
            d_tilde, ok = _solve(d, G64, 0.0, self.eps)
            failed = not ok
            return d_tilde, True

        changed = reproject_step(self.params, before, project)
        self.total_step_projections += int(changed)
        self.total_step_fallbacks += int(failed)
        return {"step_projections": float(changed), "step_fallbacks": float(failed)}

    def extra_state(self) -> dict:
        return {"total_projections": self.total_projections, "total_fallbacks": self.total_fallbacks,
                "total_step_projections": self.total_step_projections, "total_step_fallbacks": self.total_step_fallbacks}

    def load_extra_state(self, state: dict) -> None:
        self.total_projections = int(state["total_projections"])
        self.total_fallbacks = int(state["total_fallbacks"])
        self.total_step_projections = int(state.get("total_step_projections", 0))
        self.total_step_fallbacks = int(state.get("total_step_fallbacks", 0))
