"""A-GEM (Chaudhry, Ranzato, Rohrbach, Elhoseiny, ICLR 2019, "Efficient Lifelong Learning with A-GEM").

One reference gradient g_ref, the cross-entropy gradient on a random sample of
``sample_size`` entries drawn from all OTHER tasks' entries of the shared buffer (their
episodic memories). If g . g_ref < 0 the step uses g~ = g - (g . g_ref / g_ref . g_ref) g_ref
(the closed form of A-GEM's QP), else g. ``sample_size`` default 256: the episodic-memory
batch of the A-GEM paper's experiments. Departures: the memories are the shared buffer's
past-task entries (B-ranked, not a per-task ring buffer); "other tasks" are all tasks
present except the current one (in the cyclic protocol that includes tasks visited after
it in the previous epoch). The sample is drawn without replacement by the method's seeded
generator, once per optimizer step. The memories are read from the buffer once per update
(:mod:`.memories`); g and g_ref come from one forward over the current batch and the sample
together and one backward (:mod:`.fused`).

The guarantee is about the PARAMETER CHANGE d = theta_old - theta_new of every optimizer step:
g_ref . d >= 0 for that step's g_ref (computed at theta_old), up to the float32 rounding of
writing the parameters. Under plain SGD d = lr * g~ and the gradient projection gives it
(g~ . g_ref = 0 after a projection). Under any other optimizer (Adam divides by its
per-coordinate second moment, so d is not a multiple of g~) the actual change d is checked
after the step and, if d . g_ref < 0, replaced by :func:`project_agem` (d, g_ref), i.e.
theta = theta_old - d~ with d~ . g_ref = 0 ("projected Adam"); Adam's moments are left as they
are (they saw g~); counted as ``step_projections``. SGD runs take no extra work and are what
they were before the step projection existed. The guarantee is A-GEM's: against the sampled
reference gradient, not each past task (that is GEM's).
"""
from __future__ import annotations

from typing import Any

import torch

from llftc_bench.llftc.buffer import ACTION, FEATURES, SharedBuffer
from llftc_bench.methods.base import flat_params, reproject_step
from llftc_bench.methods.fused import FusedMethod
from llftc_bench.methods.hyperparameters import AGEMConfig
from llftc_bench.methods.memories import PastMemories


def project_agem(g: torch.Tensor, g_ref: torch.Tensor) -> tuple[torch.Tensor, bool]:
    """A-GEM's projection of flat gradient ``g`` against ``g_ref``; returns ``(g_tilde, projected)``.

    Projects only on conflict (g . g_ref < 0) and when g_ref is nonzero.
    """
    dot = torch.dot(g, g_ref)
    ref_sq = torch.dot(g_ref, g_ref)
    if dot >= 0 or ref_sq <= 0:
        return g, False
    return g - (dot / ref_sq) * g_ref, True


class AGEM(FusedMethod):
    """A-GEM; ``sample_size`` = entries of the reference batch (paper: 256)."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'Chaudhry, Ranzato, Rohrbach, Elhoseiny, ICLR 2019, "Efficient Lifelong Learning with A-GEM"'
    trains_on = "the current task's entries; one reference gradient from a sample of the other tasks' entries"

    name = "agem"
    config_section = "agem"
    config = AGEMConfig

    def __init__(self, net: torch.nn.Module, *, sample_size: int = 256, **base: Any) -> None:
        super().__init__(net, **base)
        if isinstance(sample_size, bool) or not isinstance(sample_size, int) or sample_size < 1:
            raise ValueError(f"sample_size={sample_size!r}: expected an int >= 1 (A-GEM paper: 256)")
        self.sample_size = sample_size
        self.total_projections = 0
        self.total_step_projections = 0

    _step: tuple[torch.Tensor, torch.Tensor] | None = None    # (theta_old, g_ref) of the step in progress

    @property
    def projects_steps(self) -> bool:
        """True when the parameter change is re-projected after the step: any optimizer but plain SGD."""
        return self.optimizer_name != "sgd"

    def memory_rows(self, past: PastMemories) -> tuple[torch.Tensor, torch.Tensor, list[int]]:
        """One group: ``sample_size`` of all past entries drawn anew (all of them when there are no more)."""
        mem = past.entries
        n = mem.batch_size[0]
        if n > self.sample_size:
            mem = mem[torch.randperm(n, generator=self.generator)[: self.sample_size]]
        return mem.get(FEATURES), mem.get(ACTION), [mem.batch_size[0]]

    def after_backward(self, task: int, buffer: SharedBuffer) -> dict[str, float]:
        self._step = None
        past, M = self.step_gradients(task, buffer)
        if not past.tasks:
            return {"projections": 0.0}
        g_ref = M[0]
        if self.projects_steps:
            self._step = (flat_params(self.params), g_ref.detach())
        g_tilde, projected = project_agem(self.current_gradient(), g_ref)
        if projected:
            self.write_gradient(g_tilde)
            self.total_projections += 1
        return {"projections": float(projected)}

    def after_step(self, task: int, buffer: SharedBuffer) -> dict[str, float] | None:
        """Under any optimizer but SGD: project the step's parameter change against g_ref (the module docstring)."""
        if self._step is None:
            return {"step_projections": 0.0} if self.projects_steps else None
        before, g_ref = self._step
        self._step = None
        changed = reproject_step(self.params, before, lambda d: project_agem(d, g_ref.double()))
        self.total_step_projections += int(changed)
        return {"step_projections": float(changed)}

    def extra_state(self) -> dict:
        return {"total_projections": self.total_projections, "total_step_projections": self.total_step_projections}

    def load_extra_state(self, state: dict) -> None:
        self.total_projections = int(state["total_projections"])
        self.total_step_projections = int(state.get("total_step_projections", 0))
