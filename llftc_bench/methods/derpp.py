"""DER++: experience replay with the network's stored logits (Buzzega, Boschini, Porrello, Abati,
Calderara, NeurIPS 2020, "Dark Experience for General Continual Learning: a Strong, Simple
Baseline", section 3, Eq. 6; reference code Mammoth's ``models/derpp.py``).

Each buffer entry carries pi_theta's logits at the time the pair entered the buffer (key
``logits`` of the shared buffer, :mod:`llftc_bench.llftc.buffer`): the method sets
``stores_logits``, so the run's buffer is made with ``logits_dim`` and the trainer records
``entry_logits`` for every pair after its episode, before the update that follows (as
Mammoth stores ``outputs.data`` of the batch it is about to step on). Entries keep their
logits through every shrink, so the selection rules apply unchanged. Each optimizer step's
loss is

    CE(net(x), y) on the current minibatch
    + alpha * MSE(net(x'), z') on one memory minibatch (z' the stored logits; the mean over
      entries and outputs, ``F.mse_loss``)
    + beta * CE(net(x''), y'') on a second memory minibatch, drawn independently.

Current and memory mirror :mod:`er` with ``replay_batch``: the current minibatch is
``batch_size`` of the current task's entries (all of them when None), a memory minibatch is
``memory_batch`` entries drawn uniformly without replacement from the past tasks' entries
(every task present but the current one, read once per update, :mod:`.memories`); when
``memory_batch`` is None it is ``batch_size`` (Mammoth's ``minibatch_size`` defaults to the
batch size), every past entry when that is None too. While no past task has an entry (the
first task) the loss is the cross-entropy alone, as Mammoth's with an empty buffer. The
draws use the method's seeded generator, in the order current, MSE memory, CE memory. A
memory minibatch that holds every past entry is the same rows for both terms, and is
forwarded once.

Cost: the current rows and the memory rows go through the network in one forward (one
backward), so a step costs about what an ER step on as many rows does
(``benchmarks/update.py``). ``alpha`` 0.1 and ``beta`` 0.5 are Mammoth's tuned values for
its smallest buffers (alpha 0.1-0.3, beta 0.5): the starting point, not tuned on this
benchmark yet. Departures: no data augmentation (the states are feature vectors), and the
memory is the shared, rule-selected buffer rather than a reservoir (the selection rule
``reservoir`` gives Mammoth's).
"""
from __future__ import annotations

import math
from typing import Any

import torch
import torch.nn.functional as F
from tensordict import TensorDict

from llftc_bench.llftc.buffer import ACTION, FEATURES, LOGITS, SharedBuffer
from llftc_bench.methods.base import Method
from llftc_bench.methods.hyperparameters import DERPPConfig
from llftc_bench.methods.memories import PastMemories


def _weight(name: str, value: float, note: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not (value >= 0 and math.isfinite(value)):
        raise ValueError(f"{name}={value!r}: expected a finite weight >= 0, i.e. in [0, inf) ({note})")
    return float(value)


class DERPP(Method):
    """DER++ (see the module docstring): CE on the current minibatch + alpha MSE to stored logits + beta CE on memory."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = ('Buzzega et al., NeurIPS 2020, "Dark Experience for General Continual Learning: a Strong, Simple '
                 'Baseline" (DER++; Mammoth\'s `models/derpp.py`)')
    trains_on = ("the current task's entries; two minibatches of the past tasks' entries, one matched to the logits "
                 "stored with each entry when it entered the buffer (`derpp.alpha`), one to its action (`derpp.beta`)")

    name = "derpp"
    config_section = "derpp"
    config = DERPPConfig
    stores_logits = True

    def __init__(self, net: torch.nn.Module, *, alpha: float = 0.1, beta: float = 0.5,
                 memory_batch: int | None = None, **base: Any) -> None:
        super().__init__(net, **base)
        self.alpha = _weight("alpha", alpha, "Mammoth: 0.1-0.3")
        self.beta = _weight("beta", beta, "Mammoth: 0.5")
        if memory_batch is not None and (isinstance(memory_batch, bool) or not isinstance(memory_batch, int)
                                         or memory_batch < 1):
            raise ValueError(f"memory_batch={memory_batch!r}: expected an int >= 1, or None for batch_size")
        self.memory_batch = memory_batch
        self._past: PastMemories | None = None
        self._memory: tuple[torch.Tensor, ...] | None = None
        self._penalty: torch.Tensor | None = None

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        if buffer.logits_dim is None:
            raise ValueError("derpp needs the logits stored with each entry, but the buffer keeps none; make it with "
                             "SharedBuffer(..., logits_dim=<pi_theta's outputs>) (a run's builder does for a method "
                             "with stores_logits)")
        self._past = PastMemories(buffer, task, self.num_updates)
        return super().train_entries(task, buffer)

    def _draw(self, n: int, k: int | None) -> torch.Tensor | None:
        """Indices of ``k`` of ``n`` rows without replacement; None for all of them."""
        return None if k is None or k >= n else torch.randperm(n, generator=self.generator)[:k]

    def minibatch(self, entries: TensorDict) -> TensorDict:
        """The current minibatch; the two memory minibatches are drawn after it and kept for :meth:`data_loss`."""
        batch = self._minibatch(entries)
        self._memory = None
        mem = self._past.entries if self._past is not None else None
        if mem is not None and mem.batch_size[0]:
            n = mem.batch_size[0]
            k = self.memory_batch if self.memory_batch is not None else self.batch_size
            feats, acts, logits = mem.get(FEATURES), mem.get(ACTION), mem.get(LOGITS)
            i_mse, i_ce = self._draw(n, k), self._draw(n, k)
            if i_mse is None:  # both are every past entry: one set of rows
                self._memory = (feats, logits, acts, None)
            else:
                self._memory = (feats[i_mse], logits[i_mse], acts[i_ce], feats[i_ce])
        return batch

    def data_loss(self, batch: TensorDict) -> torch.Tensor:
        """CE on ``batch``; the memory terms of the same step (one forward over all rows) go to :meth:`loss_penalty`."""
        if self._memory is None:
            self._penalty = None
            return self.cross_entropy(batch)
        device = self.params[0].device
        feats, target = batch.get(FEATURES).to(device), batch.get(ACTION).to(device)
        m_feats, m_logits, m_acts, c_feats = (t.to(device) if t is not None else None for t in self._memory)
        parts = [feats, m_feats] + ([c_feats] if c_feats is not None else [])
        out = self.net(torch.cat(parts, dim=0))
        n, m = feats.shape[0], m_feats.shape[0]
        if out.dim() != 2 or out.shape[1] != m_logits.shape[1]:
            raise ValueError(f"derpp: net output has shape {tuple(out.shape)}: expected (N, {m_logits.shape[1]}) "
                             "logits, the width of the stored logits")
        out_mse = out[n:n + m]
        out_ce = out_mse if c_feats is None else out[n + m:]
        self._penalty = (self.alpha * F.mse_loss(out_mse, m_logits)
                         + self.beta * F.cross_entropy(out_ce, m_acts))
        return F.cross_entropy(out[:n], target)

    def loss_penalty(self, task: int, buffer: SharedBuffer) -> torch.Tensor:
        """alpha * MSE + beta * CE of the step's memory minibatches (computed in :meth:`data_loss`); 0 without memory."""
        penalty, self._penalty = self._penalty, None
        return penalty if penalty is not None else super().loss_penalty(task, buffer)
