"""Joint: the multi-task upper reference; trains on every task's data gathered so far, at once.

Follows the "multi-task"/"joint" reference of the continual-learning literature (e.g.
Chaudhry et al. 2019, A-GEM, section 6: "a model trained jointly on all tasks"). How it
differs from :mod:`er` in this single-buffer protocol: ER trains on what the buffer holds
now (``capacity`` entries, B-ranked, so old tasks may have been ejected); joint IGNORES the
capacity: at every update it adds the buffer's entries to its own unbounded archive
(deduplicated by the buffer's ``seq``) and trains on the whole archive, every task at once.
So its data is every entry that survived at least one shrink, a superset of ER's. It does
not see pairs ejected by the shrink right after their own episode (the trainer shrinks
before it updates). The archive grows by at most ``capacity`` per update and is saved in
the state dict.

Balanced, with the others' update budget: ``steps`` steps of ``batch_size`` entries per update,
like every method, and every task seen so far weighs the same in each step's loss:

- the minibatch is stratified (:func:`~llftc_bench.llftc.selection.stratified_sizes`): ``batch_size`` split as evenly as
  possible over the archive's tasks, a task with fewer entries than its share giving all of
  them and the rest going to the others; within a task the rows are drawn uniformly without
  replacement by the method's generator (``batch_size`` None or not smaller than the
  archive: every entry);
- the loss is the mean over the tasks of each task's mean cross-entropy on its rows.

Why both: the archive is very unbalanced (a task that completed many episodes has hundreds of
entries, one that rarely did has a handful), and "joint" as an upper reference means the
multi-task objective (1/T) sum_k L_k, not the objective of whichever task filled the archive.
The per-task mean makes each step's loss that objective's estimate whatever the row counts
(a uniform minibatch with an entry-mean would weigh task k by its share of the archive);
stratifying keeps a rare task in every step instead of in a few.
"""
from __future__ import annotations

from typing import Any

import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import ENTRY_KEYS, SEQ, TASK, SharedBuffer
from llftc_bench.llftc.selection import stratified_sizes
from llftc_bench.methods.base import Method


class Joint(Method):
    """Trains on an unbounded archive of every entry the buffer held at any update, every task weighing the same."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'the multi-task reference (A-GEM paper, section 6)'
    trains_on = 'every entry that survived a shrink, kept in its own unbounded archive; each task weighs the same in each step'

    name = "joint"

    def __init__(self, net: torch.nn.Module, **base: Any) -> None:
        super().__init__(net, **base)
        self.archive: TensorDict | None = None

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        current = buffer.entries()
        if self.archive is None:
            self.archive = current.clone()
        else:
            new = current[~torch.isin(current.get(SEQ), self.archive.get(SEQ))]
            self.archive = torch.cat([self.archive, new], dim=0)
        return self.archive

    def minibatch(self, entries: TensorDict) -> TensorDict:
        """A stratified minibatch (the module docstring): tasks in ascending id order, each task's rows together."""
        n = entries.batch_size[0]
        if self.batch_size is None or self.batch_size >= n:
            return entries
        ids = entries.get(TASK)
        rows = [torch.nonzero(ids == k).flatten() for k in sorted(set(ids.tolist()))]
        sizes = stratified_sizes([len(r) for r in rows], self.batch_size)
        picked = [r[torch.randperm(len(r), generator=self.generator)[:s]] for r, s in zip(rows, sizes, strict=True)
                  if s > 0]
        return entries[torch.cat(picked)]

    def data_loss(self, batch: TensorDict) -> torch.Tensor:
        """The mean over the batch's tasks of each task's mean cross-entropy."""
        ids = batch.get(TASK)
        losses = [self.cross_entropy(batch[ids == k]) for k in sorted(set(ids.tolist()))]
        return torch.stack(losses).mean()

    def extra_state(self) -> dict:
        if self.archive is None:
            return {"archive": None}
        return {"archive": {k: self.archive.get(k).clone() for k in ENTRY_KEYS}}

    def load_extra_state(self, state: dict) -> None:
        arc = state["archive"]
        self.archive = None if arc is None else TensorDict(
            {k: v.clone() for k, v in arc.items()}, batch_size=[arc[SEQ].shape[0]])
