"""The fused step of GEM and A-GEM: the current batch's gradient and the memories' from one pass.

At every optimizer step GEM needs the gradient g of the current batch's loss and one gradient
per past task's memory (A-GEM: one, on a sample of all past tasks' memories). Taken apart, the
step costs two forwards and two backwards: ``Method.update``'s backward of the loss, then the
memories'. For pi_theta, whose parameters are all ``nn.Linear`` weights and biases,
:class:`~.gradients.GroupGradients` gives them all from ONE forward over the concatenated rows
(group 0 the current batch, then each memory group) and ONE backward. The split into the two
hooks keeps ``Method.update``'s contract: :meth:`FusedMethod.data_loss` runs the forward and
returns the mean cross-entropy of group 0's logits (so the loss is checked finite before any
gradient is taken), :meth:`FusedMethod.backward` takes the groups' gradients and writes group
0's into ``p.grad``; ``after_backward`` reads the memories' rows with :meth:`FusedMethod.step_gradients`.

Bit for bit: the batched forward's rows, the per-row weights and the per-group products are
those of the separate passes (the :mod:`.gradients` docstring), so the loss, g and the memory
rows equal those of the unfused step and a run's results do not change. That holds with torch
on one thread, as runs are (``cli/build.py``); on more, MKL splits a product's rows among its
threads by the batch's size, so a row of the 300-row batch can round otherwise (about 1e-8)
than in the current batch alone. The step is unfused
(``loss.backward()``, then the memories' gradients by :class:`~.gradients.GroupGradients` on
their own) where fusing does not apply or gains nothing: no memories (no past task), a current
batch of fewer than :data:`~.gradients.SMALL_GROUP` rows (such a group is forwarded on its own
anyway), a net outside the batched pass (a parameter that is no Linear's, a layer called twice),
and ``fuse = False`` (the class attribute ``benchmarks/update.py``'s reference sets).

A penalty that depends on the parameters (none of GEM's or A-GEM's; a subclass may add one) has
its gradient added by its own backward after the fused one.

The memories of a step are drawn in ``data_loss``, after the minibatch (``Method.update`` draws
that first): the same order of draws from the method's generator as when they were drawn after
the backward. They come from the :class:`~.memories.PastMemories` read in ``train_entries``;
``data_loss`` uses it only in the update that read it, and ``step_gradients`` outside a step of
``update`` (a direct ``after_backward`` call) reads the buffer itself and takes the memories'
gradients unfused.
"""
from __future__ import annotations

from typing import ClassVar

import torch
import torch.nn.functional as F
from tensordict import TensorDict

from llftc_bench.llftc.buffer import ACTION, FEATURES, SharedBuffer
from llftc_bench.methods.base import Method, flat_grad, set_flat_grad
from llftc_bench.methods.gradients import SMALL_GROUP, GroupGradients, GroupPass
from llftc_bench.methods.memories import PastMemories


class FusedMethod(Method):
    """Base of GEM and A-GEM. A subclass gives :meth:`memory_rows` (the memory groups of one step) and, in
    ``after_backward``, reads ``(past, M)`` with :meth:`step_gradients`, g with :meth:`current_gradient`,
    and writes the projected g with :meth:`write_gradient`."""

    #: take the current batch's and the memories' gradients in one pass (False: apart, as the reference)
    fuse: ClassVar[bool] = True

    _past: PastMemories | None = None          # the memories read by this update's train_entries
    _group_grads: GroupGradients | None = None
    _pending: tuple[PastMemories, GroupPass, bool] | None = None     # this step's pass; True when fused
    _memory_grads: tuple[PastMemories, torch.Tensor] | None = None   # this step's memory rows, for after_backward
    _grad_vector: torch.Tensor | None = None   # the flat vector whose views are p.grad after a fused backward

    def memory_rows(self, past: PastMemories) -> tuple[torch.Tensor, torch.Tensor, list[int]]:
        """``(features, actions, sizes)``: the memory groups of one step (``past`` has a task); may draw from
        :attr:`generator`."""
        raise NotImplementedError

    @property
    def group_gradients(self) -> GroupGradients:
        """The per-group gradients of :attr:`net` (made on first use)."""
        if self._group_grads is None:
            self._group_grads = GroupGradients(self.net, self.params)
        return self._group_grads

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        self._past = PastMemories(buffer, task, self.num_updates)
        return super().train_entries(task, buffer)

    def past_memories(self, task: int, buffer: SharedBuffer) -> PastMemories:
        """This update's read of the memories when it is of ``buffer`` and ``task``, else a fresh one."""
        past = self._past
        if past is None or not past.matches(buffer, task, self.num_updates):
            past = PastMemories(buffer, task, self.num_updates)
        return past

    def data_loss(self, batch: TensorDict) -> torch.Tensor:
        """The mean cross-entropy of ``batch``; inside an update with memories, from the fused forward."""
        self._pending = self._memory_grads = self._grad_vector = None
        past = self._past
        if past is None or past.update != self.num_updates or not past.tasks:
            return super().data_loss(batch)
        feats, acts, sizes = self.memory_rows(past)
        gg = self.group_gradients
        n = batch.batch_size[0]
        if self.fuse and n >= SMALL_GROUP and gg.layout is not None:
            x, y = batch.get(FEATURES), batch.get(ACTION)
            gp = gg.forward(torch.cat([x.to(feats.device), feats]), torch.cat([y.to(acts.device), acts]), [n] + sizes)
            if 0 in gp.big:
                self._pending = (past, gp, True)
                return F.cross_entropy(gp.group_logits(0), gp.rows(0)[1])
        self._pending = (past, gg.forward(feats, acts, sizes), False)
        return super().data_loss(batch)

    def backward(self, loss: torch.Tensor, penalty: torch.Tensor) -> None:
        """The fused pass's gradients (group 0's into ``p.grad``, the memories' kept); else ``loss.backward()``."""
        pending, self._pending = self._pending, None
        if pending is None or not pending[2]:
            loss.backward()
            if pending is not None:
                self._memory_grads = (pending[0], self.group_gradients.gradients(pending[1]))
            return
        past, gp, _ = pending
        rows = self.group_gradients.gradients(gp)
        offset = 0
        for p in self.params:                    # p.grad is None here: the step began with zero_grad(set_to_none)
            p.grad = rows[0, offset: offset + p.numel()].view_as(p)
            offset += p.numel()
        if penalty.requires_grad:
            penalty.backward()                   # may give p.grad new tensors: then no flat vector holds them
        else:
            self._grad_vector = rows[0]
        self._memory_grads = (past, rows[1:])

    def current_gradient(self) -> torch.Tensor:
        """The flat ``p.grad`` (:func:`~.base.flat_grad`'s order), without a copy when the fused pass wrote it."""
        vec = self._grad_vector
        if vec is not None and self._holds_grads(vec):
            return vec
        return flat_grad(self.params)

    def write_gradient(self, vec: torch.Tensor) -> None:
        """Write a flat gradient into ``p.grad`` (as :func:`~.base.set_flat_grad`), in one copy when it can."""
        target = self._grad_vector
        if target is not None and self._holds_grads(target):
            target.copy_(vec)
        else:
            set_flat_grad(self.params, vec)

    def _holds_grads(self, vec: torch.Tensor) -> bool:
        """True while every ``p.grad`` is still the fused pass's view into ``vec``."""
        offset, base = 0, vec.data_ptr()
        for p in self.params:
            if p.grad is None or p.grad.data_ptr() != base + offset * vec.element_size():
                return False
            offset += p.numel()
        return True

    def step_gradients(self, task: int, buffer: SharedBuffer) -> tuple[PastMemories, torch.Tensor]:
        """``(past, M)``: this step's memories and their gradients, one row per group of :meth:`memory_rows`
        (none when ``past`` has no task); taken now, unfused, outside a step of ``update``."""
        got, self._memory_grads = self._memory_grads, None
        if got is not None and got[0].matches(buffer, task, self.num_updates):
            return got
        past = self.past_memories(task, buffer)
        if not past.tasks:
            return past, torch.zeros(0, self.group_gradients.numel)
        return past, self.group_gradients(*self.memory_rows(past))
