"""Per-group cross-entropy gradients of pi_theta in one batched pass (GEM's rows of G).

:class:`GroupGradients` gives, for rows split into consecutive groups (GEM: one group per
past task), the flat gradient of each group's MEAN cross-entropy, one row per group, in the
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
on their own. The tests hold the two paths to each other.
"""
from __future__ import annotations

from collections.abc import Sequence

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


class GroupGradients:
    """Per-group mean cross-entropy gradients of ``net`` with respect to ``params`` (a list, the flat order).

    Call with ``features`` (N, D), ``actions`` (N,) and ``sizes`` (rows per group, each >= 1,
    summing to N); returns a (len(sizes), p) tensor, p = total numel of ``params``.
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
        #: per parameter: (index of its layer in ``layers``, True for a weight)
        self._slots: list[tuple[int, bool]] = []
        for module, kind in self.layout or []:
            if not any(module is m for m in self.layers):
                self.layers.append(module)
            self._slots.append(([id(m) for m in self.layers].index(id(module)), kind == "weight"))

    def __call__(self, features: torch.Tensor, actions: torch.Tensor, sizes: Sequence[int]) -> torch.Tensor:
        sizes = [int(s) for s in sizes]
        if any(s < 1 for s in sizes) or sum(sizes) != features.shape[0] or actions.shape[0] != features.shape[0]:
            raise ValueError(f"GroupGradients: sizes {sizes} (each >= 1) must sum to the {features.shape[0]} rows of "
                             f"features and the {actions.shape[0]} actions")
        device = self.params[0].device if self.params else features.device
        features, actions = features.to(device), actions.to(device)
        out = torch.empty(len(sizes), self.numel, device=device)
        starts = [sum(sizes[:k]) for k in range(len(sizes))]
        big = [k for k, s in enumerate(sizes) if s >= SMALL_GROUP] if self.layout is not None else []
        if big and not self._batched(features, actions, sizes, starts, big, out):
            self.layout = None      # a layer was not called exactly once on 2-D input: per group from now on
            big = []
        small = [k for k in range(len(sizes)) if k not in set(big)]
        for k in small:
            out[k] = self.one_group(features[starts[k]: starts[k] + sizes[k]],
                                    actions[starts[k]: starts[k] + sizes[k]])
        return out

    def one_group(self, features: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """The reference path: the flat gradient of the mean cross-entropy on these rows, by ``torch.autograd.grad``."""
        logits = self.net(features)
        _check_logits(logits, actions)
        grads = torch.autograd.grad(F.cross_entropy(logits, actions), self.params, allow_unused=True)
        return torch.cat([(g if g is not None else torch.zeros_like(p)).reshape(-1)
                          for g, p in zip(grads, self.params, strict=True)])

    def _batched(self, features: torch.Tensor, actions: torch.Tensor, sizes: list[int], starts: list[int],
                 groups: list[int], out: torch.Tensor) -> bool:
        """Fill ``out[k]`` for ``k in groups`` with one forward and backward; False (nothing filled) if unsupported."""
        if len(groups) == len(sizes):
            x, y, n = features, actions, sizes
        else:
            x = torch.cat([features[starts[k]: starts[k] + sizes[k]] for k in groups])
            y = torch.cat([actions[starts[k]: starts[k] + sizes[k]] for k in groups])
            n = [sizes[k] for k in groups]
        seen: dict[int, list[tuple[torch.Tensor, torch.Tensor]]] = {id(m): [] for m in self.layers}

        def record(module: torch.nn.Module, inputs: tuple, output: torch.Tensor) -> None:
            seen[id(module)].append((inputs[0], output))

        handles = [m.register_forward_hook(record) for m in self.layers]
        try:
            logits = self.net(x)
        finally:
            for h in handles:
                h.remove()
        if any(len(v) != 1 or v[0][0].dim() != 2 for v in seen.values()):
            return False
        _check_logits(logits, y)
        # row i weighs 1/n of its group: the same factor as the backward of that group's mean
        weight = torch.cat([torch.ones(s, device=x.device) / s for s in n])
        per_row = F.cross_entropy(logits, y, reduction="none")
        outputs = [seen[id(m)][0][1] for m in self.layers]
        dz = torch.autograd.grad(per_row, outputs, grad_outputs=weight)
        a = [seen[id(m)][0][0].detach() for m in self.layers]
        t = len(n)
        bounds = [0]
        for s in n:
            bounds.append(bounds[-1] + s)
        blocks: list[torch.Tensor] = []
        for i, weight_of in self._slots:
            d = dz[i]               # per group, the product and the sum its own backward takes (a bmm rounds otherwise)
            if weight_of:
                blocks.append(torch.stack([(d[bounds[k]: bounds[k + 1]].t() @ a[i][bounds[k]: bounds[k + 1]]).reshape(-1)
                                           for k in range(t)]))
            else:
                blocks.append(torch.stack([d[bounds[k]: bounds[k + 1]].sum(0) for k in range(t)]))
        out[groups] = torch.cat(blocks, dim=1)
        return True
