"""The :class:`Method` base class: the one update step of pi_theta, and the hooks methods override.

Contract with the trainer (per task visit; a visit is one task's episodes in a row: one
episode per visit in the ``cyclic`` protocol, all epochs of the task in ``sequential``)::

    method.before_task(task, buffer)
    for each episode:  ...explore, buffer.extend(pairs), buffer.shrink()...
                       stats = method.update(task, buffer)
    method.after_task(task, buffer)

:meth:`Method.update` is written once, here. Per optimizer step it

1. takes the entries ``train_entries(task, buffer)`` (default: the current task's, any
   epoch), a minibatch of them, ``minibatch(entries)`` (default: ``batch_size`` drawn
   uniformly without replacement, all of them if ``None``; joint stratifies it by task),
2. computes ``data_loss(batch) + loss_penalty(task, buffer)`` (default data loss: the mean
   ``cross_entropy(net(features), action)``; joint's: the mean over tasks of each task's),
3. raises :class:`NonFiniteLossError` if that is NaN/inf, :class:`DivergedError` if it is
   above ``max_loss`` (before any backward or step of that step, so the parameters and the
   optimizer state are unchanged; the run stops as diverged),
4. ``backward(loss, penalty)`` (default: ``loss.backward()``; GEM and A-GEM take the current
   batch's and their memories' gradients in one pass), then ``after_backward(task, buffer)``
   (GEM and A-GEM rewrite the gradients), re-checks the gradients are finite, and steps the
   optimizer,
5. ``after_step(task, buffer)``: may rewrite the parameters the step made (GEM and A-GEM
   project the parameter change itself when the optimizer is not plain SGD).

Test actors use ``net_for(task)`` (default: ``net``, the one pi_theta); a method with one
network per task (``single``) returns that task's. Before the first test episode of each test
row the trainer calls ``before_test(buffer)`` (default: nothing; ``gdumb`` trains its fresh
network on the memory there). A method with ``stores_logits`` gets a buffer that keeps, with
each pair, ``entry_logits(task, features)``: pi_theta's output when the pair entered it
(DER++'s stored logits); the others' buffers store none.

pi_theta is trained on the verb only (``action``); the object argument is chosen by the
policy's heuristic (the paper's 25 outputs are verbs too). ``net`` maps ``(N, feature_dim)``
float features to ``(N, num_actions)`` logits.

Optimizer: plain SGD by default (``optimizer="sgd"``, no momentum) because it is what the
GEM reference code trains with and the paper's Table 1 gives only lr 0.001 (the paper's code
is built on that reference); ``"adam"`` is offered since one SGD step at lr 0.001 barely moves
an MLP, but it is not the paper's setting.

``state_dict()`` holds the net, the optimizer, the minibatch generator, the counters and the
subclass's state (:meth:`Method.extra_state`), so a restored method makes the identical next
update.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, ClassVar, Literal

import torch
import torch.nn.functional as F
from tensordict import TensorDict

from llftc_bench.llftc.buffer import ACTION, FEATURES, TASK, SharedBuffer


class DivergedError(FloatingPointError):
    """Training diverged: a step's loss is NaN/inf or above the method's ``max_loss``; that step
    was not taken. ``task``, ``update`` (the method's update number, from 0), ``step`` (within
    the update), ``loss`` and ``bound`` say where and how."""

    def __init__(self, message: str, *, task: int, update: int, step: int, loss: float, bound: float) -> None:
        super().__init__(message)
        self.task, self.update, self.step, self.loss, self.bound = task, update, step, loss, bound


class NonFiniteLossError(DivergedError):
    """The loss (or the gradient about to be applied) is NaN or infinite; nothing was stepped."""


def flat_grad(params: list[torch.nn.Parameter]) -> torch.Tensor:
    """The parameters' ``.grad`` as one flat vector (zeros where a gradient is None)."""
    return torch.cat([(p.grad if p.grad is not None else torch.zeros_like(p)).reshape(-1) for p in params])


def flat_params(params: list[torch.nn.Parameter]) -> torch.Tensor:
    """The parameters' values as one flat detached vector (a copy), in :func:`flat_grad`'s order."""
    return torch.cat([p.detach().reshape(-1) for p in params]).clone()


def set_flat_params(params: list[torch.nn.Parameter], vec: torch.Tensor) -> None:
    """Write a flat vector (as returned by :func:`flat_params`) into the parameters, in place, without autograd."""
    offset = 0
    with torch.no_grad():
        for p in params:
            n = p.numel()
            p.copy_(vec[offset: offset + n].view_as(p).to(p.dtype))
            offset += n


def reproject_step(params: list[torch.nn.Parameter], before: torch.Tensor,
                   project: Callable[[torch.Tensor], tuple[torch.Tensor, bool]]) -> bool:
    """Project the parameter change of the step just taken: GEM's and A-GEM's guarantee under any optimizer.

    ``before`` is :func:`flat_params` before the step. The step taken is d = before - after
    (a descent direction, like a gradient); ``project(d)`` returns ``(d_tilde, changed)``, and
    when changed the parameters become ``before - d_tilde``. d and d_tilde are float64, the
    parameters are written in their own dtype (so the change applied differs from d_tilde by
    that rounding only). Returns ``changed``.
    """
    d = before.double() - flat_params(params).double()
    d_tilde, changed = project(d)
    if changed:
        set_flat_params(params, before.double() - d_tilde.double())
    return changed


def set_flat_grad(params: list[torch.nn.Parameter], vec: torch.Tensor) -> None:
    """Write a flat vector (as returned by :func:`flat_grad`) back into the ``.grad`` of ``params``."""
    offset = 0
    for p in params:
        n = p.numel()
        chunk = vec[offset: offset + n].view_as(p).to(p.dtype)
        if p.grad is None:
            p.grad = chunk.clone()
        else:
            p.grad.copy_(chunk)
        offset += n


class Method:
    """Base of every method; subclasses override hooks only, never :meth:`update`.

    A subclass with hyperparameters takes them as keyword arguments and passes the rest
    on: ``def __init__(self, net, *, margin: float = 0.5, **base): super().__init__(net,
    **base)``; :func:`~llftc_bench.methods.make_method` checks names against the whole chain.

    Args:
        net: pi_theta, ``(N, feature_dim) -> (N, num_actions)`` logits.
        lr: learning rate (paper Table 1: 0.001).
        steps: optimizer steps per :meth:`update` (the paper's code: one step per scene visit).
        batch_size: entries per step, sampled without replacement; ``None`` = all train entries
            (the paper: "the GEM model observes all 300 example data points").
        seed: seeds the minibatch (and A-GEM's memory) sampling generator.
        optimizer: ``"sgd"`` (default, the GEM reference) or ``"adam"``.
        max_loss: a step whose loss is above it raises :class:`DivergedError` (the run config's
            ``policy.max_loss``, 1e6: a cross-entropy starts near ln(number of verbs) and no
            finished run of the committed leaderboards exceeded 5.3; a larger loss is a diverged net
            or penalty, whose later numbers mean nothing).
    """

    name: ClassVar[str] = "base"
    #: the run config's section holding this method's hyperparameters (``gem`` -> the
    #: ``gem:`` mapping, flags ``--gem.*``); its fields are passed to the constructor as
    #: keyword arguments. None: the method has no hyperparameters of its own.
    config_section: ClassVar[str | None] = None
    #: the section's frozen dataclass (fields declared with
    #: :func:`~llftc_bench.methods.hyperparameters.setting`), read by the config machinery
    #: for YAML keys, flags, ``--help``, type checks and the config hash
    config: ClassVar[type | None] = None
    #: the paper it follows and what it trains on: a row of the methods table of docs/methods.md
    reference: ClassVar[str] = ""
    trains_on: ClassVar[str] = ""
    #: True: the run's buffer keeps each pair's :meth:`entry_logits` beside it (key ``logits``,
    #: made with ``logits_dim``); False (default): no logits are computed or stored
    stores_logits: ClassVar[bool] = False

    def __init__(self, net: torch.nn.Module, lr: float = 1e-3, steps: int = 1, batch_size: int | None = None,
                 seed: int = 0, optimizer: Literal["sgd", "adam"] = "sgd", max_loss: float = 1e6) -> None:
        if not isinstance(net, torch.nn.Module):
            raise ValueError(f"net is a {type(net).__name__}: expected a torch.nn.Module (pi_theta)")
        if not (isinstance(lr, int | float) and lr > 0 and math.isfinite(lr)):
            raise ValueError(f"lr={lr!r}: expected a positive finite float; the paper uses 0.001")
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            raise ValueError(f"steps={steps!r}: expected an int >= 1 (optimizer steps per update)")
        if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int)
                                       or batch_size < 1):
            raise ValueError(f"batch_size={batch_size!r}: expected an int >= 1, or None for all entries")
        if optimizer not in ("sgd", "adam"):
            raise ValueError(f"optimizer={optimizer!r}: expected 'sgd' or 'adam'")
        if not (isinstance(max_loss, int | float) and max_loss > 0 and math.isfinite(max_loss)):
            raise ValueError(f"max_loss={max_loss!r}: expected a positive finite loss bound, e.g. 1e6")
        self.net = net
        self.lr = float(lr)
        self.steps = steps
        self.batch_size = batch_size
        self.seed = seed
        self.optimizer_name = optimizer
        self.max_loss = float(max_loss)
        self.params = [p for p in net.parameters() if p.requires_grad]
        self.optimizer: torch.optim.Optimizer = self.make_optimizer(self.params)
        self.generator = torch.Generator().manual_seed(seed)
        self.num_updates = 0
        self.num_steps = 0

    def make_optimizer(self, params: list[torch.nn.Parameter]) -> torch.optim.Optimizer:
        """A fresh optimizer of the method's kind and lr over ``params``."""
        if self.optimizer_name == "sgd":
            return torch.optim.SGD(params, lr=self.lr)
        return torch.optim.Adam(params, lr=self.lr)

    # ------------------------------------------------------------------ hooks
    def before_task(self, task: int, buffer: SharedBuffer) -> None:
        """Called when a task visit starts. Default: nothing."""

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        """The entries the loss is computed on. Default: the current task's (all epochs)."""
        return buffer.entries(tasks=[task])

    def loss_penalty(self, task: int, buffer: SharedBuffer) -> torch.Tensor:
        """A term added to the cross-entropy (differentiable in the net's parameters). Default: 0."""
        return torch.zeros((), device=self.params[0].device if self.params else None)

    def backward(self, loss: torch.Tensor, penalty: torch.Tensor) -> None:
        """Fill every ``p.grad`` with the gradient of ``loss`` (= the data loss + ``penalty``). Default:
        ``loss.backward()``. ``penalty`` comes apart so that a method taking the data loss's gradient its
        own way (GEM's and A-GEM's fused pass, :mod:`.fused`) can add the penalty's."""
        loss.backward()

    def after_backward(self, task: int, buffer: SharedBuffer) -> dict[str, float] | None:
        """Called after backward, before the step; may rewrite ``p.grad``. Returns stats summed over steps."""
        return None

    def after_step(self, task: int, buffer: SharedBuffer) -> dict[str, float] | None:
        """Called after the optimizer step; may rewrite the parameters. Returns stats summed over steps."""
        return None

    def after_task(self, task: int, buffer: SharedBuffer) -> None:
        """Called when a task visit ends. Default: nothing."""

    def before_test(self, buffer: SharedBuffer) -> None:
        """Called before the first test episode of each test row (row 0 included). Default: nothing."""

    def entry_logits(self, task: int, features: torch.Tensor) -> torch.Tensor:
        """pi_theta's logits ``(N, num_actions)`` for the features of pairs of ``task`` about to enter the
        buffer, without autograd; stored with them when :attr:`stores_logits`."""
        with torch.no_grad():
            net = self.net_for(task)
            device = next(net.parameters()).device
            return net(features.to(device, torch.float32)).detach().to(torch.float32).cpu()

    def minibatch(self, entries: TensorDict) -> TensorDict:
        """The rows of one optimizer step. Default: ``batch_size`` of ``entries`` drawn uniformly without
        replacement by the method's generator; all of them when ``batch_size`` is None or not smaller."""
        return self._minibatch(entries)

    def data_loss(self, batch: TensorDict) -> torch.Tensor:
        """The data term of one step's loss. Default: the mean :meth:`cross_entropy` over ``batch``."""
        return self.cross_entropy(batch)

    def net_for(self, task: int) -> torch.nn.Module:
        """The network that acts when task ``task`` is tested. Default: :attr:`net`, the one pi_theta."""
        return self.net

    def extra_state(self) -> dict[str, Any]:
        """The subclass's own state for :meth:`state_dict` (tensors, numbers, dicts of them)."""
        return {}

    def load_extra_state(self, state: dict[str, Any]) -> None:
        """Inverse of :meth:`extra_state`."""

    # ------------------------------------------------------------------ the one update step
    def cross_entropy(self, entries: TensorDict) -> torch.Tensor:
        """Mean cross-entropy of ``net(features)`` against ``action`` (checks the output width)."""
        feats = entries.get(FEATURES).to(self.params[0].device if self.params else "cpu")
        target = entries.get(ACTION).to(feats.device)
        logits = self.net(feats)
        if logits.dim() != 2 or logits.shape[0] != feats.shape[0]:
            raise ValueError(f"{self.name}: net output has shape {tuple(logits.shape)}: expected "
                             f"({feats.shape[0]}, num_actions) logits")
        if target.numel() and int(target.max()) >= logits.shape[1]:
            raise ValueError(f"{self.name}: action index {int(target.max())} but the net has {logits.shape[1]} "
                             "outputs; build pi_theta with NUM_ACTIONS outputs")
        return F.cross_entropy(logits, target)

    def grad_of(self, entries: TensorDict) -> torch.Tensor:
        """Flat gradient of the cross-entropy on ``entries`` at the current parameters (no penalty).

        Uses ``torch.autograd.grad``, so the ``.grad`` fields (the current step's gradient) are untouched.
        """
        ce = self.cross_entropy(entries)
        grads = torch.autograd.grad(ce, self.params, allow_unused=True)
        return torch.cat([(g if g is not None else torch.zeros_like(p)).reshape(-1)
                          for g, p in zip(grads, self.params, strict=True)])

    def _minibatch(self, entries: TensorDict) -> TensorDict:
        n = entries.batch_size[0]
        if self.batch_size is None or self.batch_size >= n:
            return entries
        idx = torch.randperm(n, generator=self.generator)[: self.batch_size]
        return entries[idx]

    def update(self, task: int, buffer: SharedBuffer) -> dict[str, float]:
        """Train pi_theta on ``train_entries(task, buffer)`` for ``steps`` steps.

        Returns ``{"loss": mean total loss over steps (NaN if no step), "ce": mean cross-entropy,
        "penalty": mean penalty, "entries": number of train entries, "tasks": number of tasks in
        them, "steps": steps taken, ...}`` plus the sums of what :meth:`after_backward` returned.
        With no train entries it takes no step. Raises :class:`NonFiniteLossError` on a NaN/inf
        loss or gradient and :class:`DivergedError` on a loss above ``max_loss``, naming the
        method, task, update, step and loss, without taking that step.
        """
        entries = self.train_entries(task, buffer)
        n = entries.batch_size[0] if entries is not None else 0
        stats: dict[str, float] = {"loss": math.nan, "ce": math.nan, "penalty": math.nan, "entries": float(n),
                                   "tasks": float(len(set(entries.get(TASK).tolist()))) if n else 0.0,
                                   "steps": 0.0}
        if n == 0:
            return stats
        losses, ces, pens = [], [], []
        extra: dict[str, float] = {}
        for step in range(self.steps):
            batch = self.minibatch(entries)
            self.optimizer.zero_grad(set_to_none=True)
            ce = self.data_loss(batch)
            penalty = self.loss_penalty(task, buffer)
            loss = ce + penalty
            value = float(loss.detach())
            where = dict(task=task, update=self.num_updates, step=step, loss=value, bound=self.max_loss)
            if not math.isfinite(value):
                raise NonFiniteLossError(
                    f"method {self.name!r}, task {task}, update {self.num_updates}, step {step}: loss is {value} "
                    f"(cross-entropy {float(ce.detach())}, penalty {float(penalty.detach())}); no step taken. Check "
                    "the buffer's features for NaN/inf and lower lr if the net diverged", **where)
            if value > self.max_loss:
                raise DivergedError(
                    f"method {self.name!r}, task {task}, update {self.num_updates}, step {step}: loss {value:.4g} "
                    f"(cross-entropy {float(ce.detach()):.4g}, penalty {float(penalty.detach()):.4g}) is above "
                    f"max_loss {self.max_loss:.4g}; no step taken", **where)
            self.backward(loss, penalty)
            hook_stats = self.after_backward(task, buffer) or {}
            for k, v in hook_stats.items():
                extra[k] = extra.get(k, 0.0) + float(v)
            if not all(torch.isfinite(p.grad).all() for p in self.params if p.grad is not None):
                self.optimizer.zero_grad(set_to_none=True)
                raise NonFiniteLossError(f"method {self.name!r}, task {task}, update {self.num_updates}, step {step}: "
                                         "the gradient has NaN/inf entries after after_backward; no step taken",
                                         **where)
            self.optimizer.step()
            for k, v in (self.after_step(task, buffer) or {}).items():
                extra[k] = extra.get(k, 0.0) + float(v)
            losses.append(value)
            ces.append(float(ce.detach()))
            pens.append(float(penalty.detach()))
            self.num_steps += 1
        self.num_updates += 1
        stats.update(loss=sum(losses) / len(losses), ce=sum(ces) / len(ces), penalty=sum(pens) / len(pens),
                     steps=float(len(losses)))
        stats.update(extra)
        return stats

    # ------------------------------------------------------------------ checkpoint
    def state_dict(self) -> dict[str, Any]:
        """Net, optimizer, generator, counters and the subclass's :meth:`extra_state`."""
        return {"name": self.name, "net": self.net.state_dict(), "optimizer": self.optimizer.state_dict(),
                "generator": self.generator.get_state(), "num_updates": self.num_updates,
                "num_steps": self.num_steps, "extra": self.extra_state()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state_dict` of the same method."""
        if state.get("name") != self.name:
            raise ValueError(f"load_state_dict: checkpoint is of method {state.get('name')!r}, this is "
                             f"{self.name!r}; make the method with --method {state.get('name')}")
        self.net.load_state_dict(state["net"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.generator.set_state(state["generator"])
        self.num_updates = int(state["num_updates"])
        self.num_steps = int(state["num_steps"])
        self.load_extra_state(state["extra"])
