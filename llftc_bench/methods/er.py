"""Experience replay: train on the current task's entries and the past tasks' memories.

Follows ER as in Chaudhry et al. 2019, "On Tiny Episodic Memories in Continual Learning"
(arXiv 1902.10486, Algorithm 1): each step's loss is the mean cross-entropy over the
current minibatch concatenated with a minibatch drawn from the episodic memory.

- ``replay_batch=None`` (default): one (mini)batch over every entry of the shared buffer,
  all tasks together, so a task weighs as many entries as the buffer holds of it (the
  buffer already mixes the tasks).
- ``replay_batch=k``: each step draws the current task's minibatch (``batch_size``, all of
  them when None) and, beside it, ``k`` entries uniformly without replacement from the
  past tasks' entries (every task but the current one; all of them if fewer), as the ER
  paper's memory minibatch. The past tasks' entries are read once per update
  (:mod:`.memories`); both draws use the method's seeded generator.
"""
from __future__ import annotations

from typing import Any

import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.methods.base import Method
from llftc_bench.methods.hyperparameters import ERConfig
from llftc_bench.methods.memories import PastMemories


class ER(Method):
    """``train_entries`` = every entry of the buffer; with ``replay_batch``, the current task's plus a memory minibatch."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'Chaudhry et al. 2019, "On Tiny Episodic Memories in Continual Learning"'
    trains_on = "every entry of the shared buffer; with `er.replay_batch`, the current task's entries and a minibatch of the past tasks'"

    name = "er"
    config_section = "er"
    config = ERConfig

    def __init__(self, net: torch.nn.Module, *, replay_batch: int | None = None, **base: Any) -> None:
        super().__init__(net, **base)
        if replay_batch is not None and (isinstance(replay_batch, bool) or not isinstance(replay_batch, int)
                                         or replay_batch < 1):
            raise ValueError(f"replay_batch={replay_batch!r}: expected an int >= 1, or None to train on every entry")
        self.replay_batch = replay_batch

    _past: PastMemories | None = None

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        if self.replay_batch is None:
            return buffer.entries()
        self._past = PastMemories(buffer, task, self.num_updates)
        return super().train_entries(task, buffer)

    def minibatch(self, entries: TensorDict) -> TensorDict:
        batch = self._minibatch(entries)
        if self.replay_batch is None or self._past is None:
            return batch
        mem = self._past.entries
        n = mem.batch_size[0]
        if n == 0:
            return batch
        if n > self.replay_batch:
            mem = mem[torch.randperm(n, generator=self.generator)[: self.replay_batch]]
        return torch.cat([batch, mem], dim=0)
