"""Joint: the multi-task upper reference; trains on every pair of every task seen so far, at once.

Follows the "multi-task"/"joint" reference of the continual-learning literature (e.g.
Chaudhry et al. 2019, A-GEM, section 6: "a model trained jointly on all tasks"). One
definition in every suite: every (state, action) pair of every task seen so far, held in
an unbounded buffer (``buffer.capacity`` null: nothing is ever ejected, so neither the
selection rule nor the first-episode shrink of rule ``b`` removes a pair), trained on with
the same per-update budget as every other method. The run's builder gives joint that
buffer: the config machinery sets ``buffer.capacity`` to null for it whatever the preset
says and refuses a bounded one set by a flag (:data:`llftc_bench.protocol.plan.UNBOUNDED_BUFFER`),
and :meth:`Joint.train_entries` refuses a bounded buffer, so no joint run can train on a
subset. How it differs from :mod:`er`: ER trains on what a bounded buffer holds now
(``capacity`` entries, old tasks' may have been ejected); joint on all of it.

Balanced, with the others' update budget: ``steps`` steps of ``batch_size`` entries per update,
like every method, and every task seen so far weighs the same in each step's loss:

- the minibatch is stratified (:func:`~llftc_bench.llftc.selection.stratified_sizes`): ``batch_size`` split as evenly as
  possible over the buffer's tasks, a task with fewer entries than its share giving all of
  them and the rest going to the others; within a task the rows are drawn uniformly without
  replacement by the method's generator (``batch_size`` None or not smaller than the
  buffer: every entry);
- the loss is the mean over the tasks of each task's mean cross-entropy on its rows.

Why both: the buffer is very unbalanced (a task that completed many episodes has hundreds of
entries, one that rarely did has a handful), and "joint" as an upper reference means the
multi-task objective (1/T) sum_k L_k, not the objective of whichever task filled the buffer.
The per-task mean makes each step's loss that objective's estimate whatever the row counts
(a uniform minibatch with an entry-mean would weigh task k by its share of the buffer);
stratifying keeps a rare task in every step instead of in a few.
"""
from __future__ import annotations

import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import TASK, SharedBuffer
from llftc_bench.llftc.selection import stratified_sizes
from llftc_bench.methods.base import Method


class Joint(Method):
    """Trains on every entry of an unbounded buffer (every pair of every task seen so far), every task weighing the same."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'the multi-task reference (A-GEM paper, section 6)'
    trains_on = ("every pair of every task seen so far (its buffer is unbounded in every suite, see below); each task "
                 "weighs the same in each step, with the others' steps and batch size")

    name = "joint"

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        """Every entry of the buffer; ValueError when the buffer is bounded (it could have ejected a pair)."""
        if buffer.capacity is not None:
            raise ValueError(f"joint trains on every pair of every task seen so far, but the buffer keeps "
                             f"capacity={buffer.capacity} entries{' per task' if buffer.per_task else ''}; make it "
                             "with capacity=None (unbounded; in a run config: buffer.capacity null)")
        return buffer.entries()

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
