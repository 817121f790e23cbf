"""GDumb: learn nothing from the stream; before each test, train a fresh network on the memory alone
(Prabhu, Torr, Dokania, ECCV 2020, "GDumb: A Simple Approach that Questions Our Progress in
Continual Learning", section 3).

GDumb has two parts: a greedy sampler that keeps a class-balanced memory, and a learner that,
whenever the model is asked for, trains a network from scratch on that memory only. Here
the memory is the shared buffer and its selection rule is the sampler: under ``b`` the
paper's lowest-B entries over all tasks, under ``b_balanced`` the lowest B within equal
per-task quotas, the counterpart of GDumb's class-balanced sampler (a task here is what a
class is there: the unit the quotas balance). The learner:

- :meth:`GDumb.update` (every training episode) takes no step: ``train_entries`` is empty
  outside :meth:`GDumb.before_test`, so the stream leaves the network untouched;
- :meth:`GDumb.before_test` (the trainer calls it before the first episode of every test
  row) re-initialises the network in place, from the seed ``init_seed(seed, fit)`` of the
  row's fit number (:func:`~llftc_bench.methods.single.init_seed`, drawn inside
  ``torch.random.fork_rng``, so the global generator is untouched), makes a fresh optimizer,
  and trains it for ``steps`` optimizer steps (``gdumb.steps``) of ``batch_size`` entries of
  the whole memory (every entry of every task), with the run's optimizer and lr, through
  the one :meth:`~llftc_bench.methods.base.Method.update` (so the divergence checks hold).
  Every test policy of the row then uses that network.

An empty memory at a test row (row 0, before any training, and any row before the first
completed episode) is not refused: the row tests the fresh, untrained network of that fit,
the same network the memory would have been trained from. A resumed run is the
uninterrupted one: the network, the optimizer, the generator and the fit counter are in the
checkpoint, and a row already begun is not fitted again.

Departures: no cutmix, no SGDR schedule and no early stopping on a held-out set (the states
are feature vectors and the budget is a number of steps); ``steps`` 500 is a starting
point, not tuned on this benchmark yet.
"""
from __future__ import annotations

from typing import Any

import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.methods.base import Method
from llftc_bench.methods.hyperparameters import GDumbConfig
from llftc_bench.methods.single import init_seed


class GDumb(Method):
    """No learning from the stream; a fresh network trained on the whole memory before each test row."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = ('Prabhu, Torr, Dokania, ECCV 2020, "GDumb: A Simple Approach that Questions Our Progress in '
                 'Continual Learning"')
    trains_on = ("nothing from the stream; before each test row a fresh network, `gdumb.steps` steps on every entry "
                 "of the buffer (the memory alone; its class-balanced sampler is `buffer.selection` `b_balanced`)")

    name = "gdumb"
    config_section = "gdumb"
    config = GDumbConfig

    def __init__(self, net: torch.nn.Module, *, fit_steps: int = 500, **base: Any) -> None:
        super().__init__(net, **base)
        if isinstance(fit_steps, bool) or not isinstance(fit_steps, int) or fit_steps < 1:
            raise ValueError(f"fit_steps={fit_steps!r} (gdumb.steps): expected an int >= 1, i.e. in [1, inf) "
                             "(optimizer steps on the memory before each test row)")
        #: steps of a fit (``gdumb.steps``); ``self.steps`` (``policy.steps``) is the stream's, which takes none
        self.fit_steps = fit_steps
        self.stream_steps = self.steps
        #: fits made so far (the next fit's network is drawn from ``init_seed(seed, fits)``)
        self.fits = 0
        #: the task of the latest training episode: where a fit that diverges is reported
        self.task = 0
        self._fitting = False

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        """Every entry of the buffer while fitting; none otherwise (the stream trains nothing)."""
        entries = buffer.entries()
        if not self._fitting:
            self.task = task
            return entries[:0]
        return entries

    def reinitialise(self) -> None:
        """The network re-drawn in place from ``init_seed(seed, fits)`` and a fresh optimizer."""
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(init_seed(self.seed, self.fits))
            for module in self.net.modules():
                reset = getattr(module, "reset_parameters", None)
                if callable(reset):
                    reset()
        self.optimizer = self.make_optimizer(self.params)

    def before_test(self, buffer: SharedBuffer) -> None:
        """A fresh network, trained for ``fit_steps`` steps on the whole memory (untrained when it is empty)."""
        self.reinitialise()
        self.fits += 1
        self._fitting, self.steps = True, self.fit_steps
        try:
            self.update(self.task, buffer)
        finally:
            self._fitting, self.steps = False, self.stream_steps

    def extra_state(self) -> dict:
        return {"fits": self.fits, "task": self.task}

    def load_extra_state(self, state: dict) -> None:
        self.fits, self.task = int(state["fits"]), int(state["task"])
