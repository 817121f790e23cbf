"""The past tasks' episodic memories, read from the shared buffer once per update.

GEM and A-GEM need, at every optimizer step, the entries of every task other than the
current one. The buffer does not change during :meth:`Method.update`, so they read it once,
in their ``train_entries`` hook (called once at the start of each update), and every step
reuses that :class:`PastMemories`. A read is tied to the buffer, the task and the method's
``num_updates``: :meth:`PastMemories.matches` fails for any other update, so a step outside
the update that made it (e.g. a direct ``after_backward`` call) reads the buffer afresh.

The rows are those of ``buffer.entries()`` whose task is not the current one, in the
buffer's ``seq`` order (A-GEM samples from them in that order); :meth:`PastMemories.grouped`
gives them task by task (ascending task ids, ``seq`` order within a task), i.e. the rows of
``buffer.entries(tasks=[k])`` for each past task k, concatenated.
"""
from __future__ import annotations

import weakref

import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import ACTION, FEATURES, TASK, SharedBuffer


class PastMemories:
    """The entries of every task other than ``task`` that ``buffer`` holds, read once.

    Attributes:
        entries: those entries (all keys), in ``seq`` order.
        tasks: the past task ids present, ascending.
    """

    def __init__(self, buffer: SharedBuffer, task: int, update: int) -> None:
        everything = buffer.entries()
        self.entries: TensorDict = everything[everything.get(TASK) != task]
        self.tasks: list[int] = sorted(set(self.entries.get(TASK).tolist()))
        self._key = (weakref.ref(buffer), task, update)
        self._grouped: tuple[torch.Tensor, torch.Tensor, list[int]] | None = None

    @property
    def update(self) -> int:
        """The method's update number this read was made in."""
        return self._key[2]

    def matches(self, buffer: SharedBuffer, task: int, update: int) -> bool:
        """True when this read is of ``buffer`` for ``task`` in update number ``update``."""
        ref, t, u = self._key
        return ref() is buffer and t == task and u == update

    def grouped(self) -> tuple[torch.Tensor, torch.Tensor, list[int]]:
        """``(features, actions, sizes)``: the rows task by task in :attr:`tasks` order; ``sizes[i]`` rows of task i."""
        if self._grouped is None:
            ids = self.entries.get(TASK)
            rows = [torch.nonzero(ids == k).flatten() for k in self.tasks]
            order = torch.cat(rows) if rows else torch.zeros(0, dtype=torch.int64)
            self._grouped = (self.entries.get(FEATURES)[order], self.entries.get(ACTION)[order],
                             [len(r) for r in rows])
        return self._grouped

    def sampled(self, k: int, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor, list[int]]:
        """As :meth:`grouped`, with at most ``k`` rows of each task drawn uniformly without replacement
        by ``generator`` (one ``randperm`` per task with more than ``k`` rows, in :attr:`tasks` order)."""
        feats, acts, sizes = self.grouped()
        picked, out_sizes, start = [], [], 0
        for n in sizes:
            idx = torch.arange(start, start + n)
            if n > k:
                idx = idx[torch.randperm(n, generator=generator)[:k]]
            picked.append(idx)
            out_sizes.append(len(idx))
            start += n
        order = torch.cat(picked) if picked else torch.zeros(0, dtype=torch.int64)
        return feats[order], acts[order], out_sizes
