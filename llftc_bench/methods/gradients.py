"""Per-group cross-entropy gradients of pi_theta in one batched pass (GEM's g and rows of G).

:class:`GroupGradients` gives, for rows split into consecutive groups (GEM's fused step: the
current batch, then one group per past task, :mod:`.fused`), the flat gradient of each group's MEAN cross-entropy, one row per group, in the
parameter order of :func:`~llftc_bench.methods.base.flat_grad`: what one
``torch.autograd.grad`` per group gives, without one forward and backward per group.

How: when every trainable parameter is the weight or bias of an ``nn.Linear`` called once
per forward on 2-D input (pi_theta's MLP), one forward over all rows records each layer's
input a and output z; one backward of ``sum_i ce_i / n_group(i)`` gives dL/dz per row; a
layer's per-group gradients are then ``dz_k^T a_k`` (weight) and ``sum_rows dz_k`` (bias)
over the group's rows -- the per-example gradient trick of Goodfellow 2015, "Efficient
Per-Example Gradient Computations" (arXiv 1510.01799), summed per group instead of per
example. Any other net (or a layer called twice) takes one ``torch.autograd.grad`` per group.

Bit for bit: the batched pass computes the same products and sums as the per-group
backward (the same row-wise forward, the same 1/n weight of each row as the mean's backward,
each group's weight gradient as one matrix product over its own rows, its bias gradient as
one sum over them), so on this project's CPU builds the rows equal the per-group results
exactly; groups of fewer than :data:`SMALL_GROUP` rows are the exception (a matrix product of
so few rows takes BLAS's matrix-vector path, which rounds differently), so they are computed
on their own. That is with torch on one thread, as runs are: on more, MKL splits a
product's rows among its threads by the batch's size, and a row can round otherwise. The
tests hold the two paths to each other (``tests/test_fused_step.py``: bit for bit on one thread).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
import torch.nn.functional as F

#: groups with fewer rows than this are forwarded on their own (see the module docstring)
SMALL_GROUP = 5


def _check_logits(logits: torch.Tensor, actions: torch.Tensor) -> None:
    if logits.dim() != 2 or logits.shape[0] != actions.shape[0]:
        raise ValueError(f"net output has shape {tuple(logits.shape)}: expected ({actions.shape[0]}, num_actions) "
                         "logits")
    if actions.numel() and int(actions.max()) >= logits.shape[1]:
        raise ValueError(f"action index {int(actions.max())} but the net has {logits.shape[1]} outputs; build "
                         "pi_theta with NUM_ACTIONS outputs")


class GroupPass:
    """The forward half of :class:`GroupGradients`: the rows, their groups and the recorded batched forward.

    Attributes:
        features, actions: all rows (on the parameters' device); ``sizes``: rows per group.
        big: the groups in the batched forward, ascending (the others are computed on their own
            by :meth:`GroupGradients.gradients`).
        logits: the net's output on the big groups' rows (``big`` order, each group's rows
            together), detached; None when no group is batched.
    """

    def __init__(self, features: torch.Tensor, actions: torch.Tensor, sizes: list[int]) -> None:
        self.features, self.actions, self.sizes = features, actions, sizes
        self.starts = [sum(sizes[:k]) for k in range(len(sizes))]
        self.big: list[int] = []
        self.logits: torch.Tensor | None = None
        #: (logits with their graph, each layer's input, each layer's output, the batched rows' actions)
        self.graph: tuple[torch.Tensor, list[torch.Tensor], list[torch.Tensor], torch.Tensor] | None = None

    def rows(self, k: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Group ``k``'s features and actions."""
        s = slice(self.starts[k], self.starts[k] + self.sizes[k])
        return self.features[s], self.actions[s]

    def group_logits(self, k: int) -> torch.Tensor:
        """The batched forward's logits of group ``k`` (``k`` in :attr:`big`), bit for bit the net's on its rows alone."""
        if k not in self.big or self.logits is None:
            raise ValueError(f"group {k} is not in the batched forward (groups {self.big}); forward it on its own")
        start = sum(self.sizes[j] for j in self.big[: self.big.index(k)])
        return self.logits[start: start + self.sizes[k]]


class GroupGradients:
    """Per-group mean cross-entropy gradients of ``net`` with respect to ``params`` (a list, the flat order).

    Call with ``features`` (N, D), ``actions`` (N,) and ``sizes`` (rows per group, each >= 1,
    summing to N); returns a (len(sizes), p) tensor, p = total numel of ``params``. The call is
    :meth:`forward` then :meth:`gradients`; a caller that needs a group's loss before its
    gradients (GEM's fused step: the current task's loss is checked finite before any
    gradient is taken) calls the two apart and reads the loss off :meth:`GroupPass.group_logits`.
    """

    def __init__(self, net: torch.nn.Module, params: Sequence[torch.nn.Parameter]) -> None:
        self.net = net
        self.params = list(params)
        self.numel = sum(p.numel() for p in self.params)
        owner: dict[int, tuple[torch.nn.Linear, str]] = {}
        for module in net.modules():
            if isinstance(module, torch.nn.Linear):
                for kind in ("weight", "bias"):
                    p = getattr(module, kind)
                    if p is not None:
                        owner.setdefault(id(p), (module, kind))
        #: per parameter: (its Linear, "weight"/"bias"); None when some parameter is not a Linear's
        self.layout: list[tuple[torch.nn.Linear, str]] | None = (
            [owner[id(p)] for p in self.params] if all(id(p) in owner for p in self.params) else None)
        self.layers: list[torch.nn.Linear] = []
        #: per parameter: (index of its layer in ``layers``, True for a weight, its offset in the flat vector)
        self._slots: list[tuple[int, bool, int]] = []
        offset = 0
        for (module, kind), p in zip(self.layout or [], self.params, strict=False):
            if not any(module is m for m in self.layers):
                self.layers.append(module)
            self._slots.append(([id(m) for m in self.layers].index(id(module)), kind == "weight", offset))
            offset += p.numel()
        self._seen: list[list[tuple[torch.Tensor, torch.Tensor]]] = [[] for _ in self.layers]
        self._recorders = [self._recorder(i, m) for i, m in enumerate(self.layers)]
        self._work: _Work | None = None

    def _recorder(self, i: int, module: torch.nn.Linear) -> Callable[..., torch.Tensor]:
        """Layer ``i``'s own forward, recording its input and output. :meth:`_record` sets it as the layer's
        ``forward`` for one call of the net: a forward hook would do the same, but a module with hooks is called
        through torch's slow path, which cost about as much as the layer itself here."""
        forward = type(module).forward

        def record(x: torch.Tensor, *args, **kwargs) -> torch.Tensor:
            z = forward(module, x, *args, **kwargs)
            self._seen[i].append((x, z))
            return z
        return record

    def __call__(self, features: torch.Tensor, actions: torch.Tensor, sizes: Sequence[int]) -> torch.Tensor:
        return self.gradients(self.forward(features, actions, sizes))

    def forward(self, features: torch.Tensor, actions: torch.Tensor, sizes: Sequence[int]) -> GroupPass:
        """Check the groups and run the batched forward over the groups of at least :data:`SMALL_GROUP` rows."""
        sizes = [int(s) for s in sizes]
        if any(s < 1 for s in sizes) or sum(sizes) != features.shape[0] or actions.shape[0] != features.shape[0]:
            raise ValueError(f"GroupGradients: sizes {sizes} (each >= 1) must sum to the {features.shape[0]} rows of "
                             f"features and the {actions.shape[0]} actions")
        device = self.params[0].device if self.params else features.device
        gp = GroupPass(features.to(device), actions.to(device), sizes)
        big = [k for k, s in enumerate(sizes) if s >= SMALL_GROUP] if self.layout is not None else []
        if big and not self._record(gp, big):
            self.layout = None      # a layer was not called exactly once on 2-D input: per group from now on
        return gp

    def gradients(self, gp: GroupPass) -> torch.Tensor:
        """The (len(sizes), p) per-group gradients of a :meth:`forward`: one backward for the batched groups,
        one ``torch.autograd.grad`` for each other group. A new tensor (the caller may keep it)."""
        if gp.graph is None:
            out = torch.empty(len(gp.sizes), self.numel, device=gp.features.device)
        else:
            out = self._products(gp)
        done = set(gp.big)
        for k in range(len(gp.sizes)):
            if k not in done:
                out[k] = self.one_group(*gp.rows(k))
        return out

    def one_group(self, features: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """The reference path: the flat gradient of the mean cross-entropy on these rows, by ``torch.autograd.grad``."""
        logits = self.net(features)
        _check_logits(logits, actions)
        grads = torch.autograd.grad(F.cross_entropy(logits, actions), self.params, allow_unused=True)
        return torch.cat([(g if g is not None else torch.zeros_like(p)).reshape(-1)
                          for g, p in zip(grads, self.params, strict=True)])

    def _record(self, gp: GroupPass, groups: list[int]) -> bool:
        """The batched forward of ``groups`` into ``gp``; False (nothing recorded) if the net is unsupported."""
        if len(groups) == len(gp.sizes):
            x, y = gp.features, gp.actions
        else:
            x = torch.cat([gp.rows(k)[0] for k in groups])
            y = torch.cat([gp.rows(k)[1] for k in groups])
        if any("forward" in m.__dict__ for m in self.layers):
            return False                         # a layer's forward is already replaced: leave it alone
        seen = self._seen = [[] for _ in self.layers]
        for m, recorder in zip(self.layers, self._recorders, strict=True):
            m.__dict__["forward"] = recorder     # an instance attribute: the module's call stays on its fast path
        try:
            logits = self.net(x)
        finally:
            for m in self.layers:
                del m.__dict__["forward"]
        if any(len(v) != 1 or v[0][0].dim() != 2 for v in seen):
            return False
        _check_logits(logits, y)
        gp.big, gp.logits = groups, logits.detach()
        gp.graph = (logits, [v[0][0].detach() for v in seen], [v[0][1] for v in seen], y)
        return True

    def _products(self, gp: GroupPass) -> torch.Tensor:
        """The batched groups' rows of a new (len(sizes), p) tensor: one backward to every layer's output, then
        per group the product and the sum its own backward takes (a bmm over the groups rounds otherwise)."""
        logits, a, z, y = gp.graph
        gp.graph = None                           # the graph is used once
        work = self._work_for(gp, logits.device)
        dz = torch.autograd.grad(F.cross_entropy(logits, y, reduction="none"), z, grad_outputs=work.weight)
        for (i, weight_of, _), targets in zip(self._slots, work.targets, strict=True):
            if weight_of:
                for target, d, x in zip(targets, dz[i].split(work.n), a[i].split(work.n), strict=True):
                    torch.mm(d.t(), x, out=target)
            else:
                for target, d in zip(targets, dz[i].split(work.n), strict=True):
                    torch.sum(d, 0, out=target)
        return work.out.clone()

    def _work_for(self, gp: GroupPass, device: torch.device) -> _Work:
        """The buffers of :meth:`_products` for this pass's groups, kept while the groups stay the same (within
        one update they do): making the views of every block of every group cost as much as the products."""
        key = (tuple(gp.sizes), tuple(gp.big), device)
        if self._work is None or self._work.key != key:
            self._work = _Work(key, [gp.sizes[k] for k in gp.big], gp.big, self._slots, self.params, device)
        return self._work


class _Work:
    """:meth:`GroupGradients._products`' output buffer, its per-(parameter, group) views and the per-row weights."""

    def __init__(self, key: tuple, n: list[int], groups: list[int], slots: list[tuple[int, bool, int]],
                 params: list[torch.nn.Parameter], device: torch.device) -> None:
        self.key, self.n = key, n
        self.out = torch.zeros(len(key[0]), sum(p.numel() for p in params), device=device)
        #: row i weighs 1/n of its group: the same factor as the backward of that group's mean
        self.weight = torch.cat([torch.ones(s, device=device) / s for s in n])
        self.targets = [[self.out[row, offset: offset + p.numel()].view_as(p) for row in groups]
                        for (_, _, offset), p in zip(slots, params, strict=True)]
