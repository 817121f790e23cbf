"""EWC (Kirkpatrick et al., PNAS 2017) and online EWC (Schwarz et al., ICML 2018, "Progress & Compress").

Loss = cross-entropy on the current task + sum over past tasks k of
(lambda / 2) * sum_i F_k,i (theta_i - theta*_k,i)^2.

F_k is the diagonal EMPIRICAL Fisher at theta*_k (the parameters at the end of the task
visit): the MEAN over the task's entries of the squared per-sample gradient of the
log-likelihood log p(action | features) (computed one sample at a time; :func:`diagonal_fisher`).
Not the square of the mean gradient (the GEM repository's slip, its issue #7). "Empirical":
the observed actions are the labels, not actions sampled from the model.

Online (``online=True``): one running Fisher F <- gamma * F + F_k and one anchor theta* (the
latest task's), as in Schwarz 2018 (without its Fisher normalisation).

Defaults: ``ewc_lambda`` = 100 and ``gamma`` = 1.0 are this benchmark's choices: Kirkpatrick 2017 tunes
lambda per benchmark and Schwarz 2018 tunes gamma, neither gives one value for this setting;
tune them before citing a number, on validation seeds only (``python -m llftc_bench.tune
--method ewc --param ewc.lambda ...``; run seeds >= 1000, :mod:`llftc_bench.protocol.seeds`).

Departures: the Fisher of task k uses task k's entries left in the shared buffer at the end
of the visit (B-ranked, possibly few). In the cyclic protocol a task is visited once per
epoch: each visit REPLACES that task's (F_k, theta*_k); the penalty skips the current task's
own anchor (so revisiting a task is not held back by its own old solution). A visit that
leaves no entries of its task keeps its previous (F_k, theta*_k) (online: adds nothing).
"""
from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F

from llftc_bench.llftc.buffer import ACTION, FEATURES, SharedBuffer
from llftc_bench.methods.base import Method
from llftc_bench.methods.hyperparameters import EWCConfig


def diagonal_fisher(net: torch.nn.Module, features: torch.Tensor, actions: torch.Tensor) -> list[torch.Tensor]:
    """Mean over samples of the squared gradient of log p(action_i | features_i), per parameter.

    Returns one tensor per trainable parameter of ``net`` (same shapes), detached.
    """
    params = [p for p in net.parameters() if p.requires_grad]
    fisher = [torch.zeros_like(p) for p in params]
    n = features.shape[0]
    for i in range(n):
        logp = F.log_softmax(net(features[i: i + 1]), dim=-1)[0, actions[i]]
        grads = torch.autograd.grad(logp, params, allow_unused=True)
        for f, g in zip(fisher, grads, strict=True):
            if g is not None:
                f.add_(g.detach() ** 2)
    return [f / max(n, 1) for f in fisher]


def ewc_penalty(params: list[torch.Tensor], fisher: list[torch.Tensor], anchor: list[torch.Tensor],
                ewc_lambda: float) -> torch.Tensor:
    """(lambda / 2) * sum_i F_i (theta_i - theta*_i)^2 over all parameter tensors."""
    total = torch.zeros((), device=params[0].device)
    for p, f, a in zip(params, fisher, anchor, strict=True):
        total = total + (f * (p - a) ** 2).sum()
    return 0.5 * ewc_lambda * total


class EWC(Method):
    """EWC; ``ewc_lambda`` the penalty weight, ``online`` switches to online EWC with decay ``gamma``."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'Kirkpatrick et al., PNAS 2017'
    trains_on = "the current task's entries plus the diagonal empirical-Fisher penalty of every past task (`ewc.lambda`)"

    name = "ewc"
    config_section = "ewc"
    config = EWCConfig

    def __init__(self, net: torch.nn.Module, *, ewc_lambda: float = 100.0, online: bool = False, gamma: float = 1.0,
                 **base: Any) -> None:
        super().__init__(net, **base)
        if not ewc_lambda >= 0:
            raise ValueError(f"ewc_lambda={ewc_lambda!r}: expected >= 0")
        if not 0 <= gamma <= 1:
            raise ValueError(f"gamma={gamma!r}: expected 0 <= gamma <= 1 (1 = no decay)")
        self.ewc_lambda = float(ewc_lambda)
        self.online = bool(online)
        self.gamma = float(gamma)
        # offline: task id -> per-parameter tensors; online: the single running Fisher under key -1
        self.fishers: dict[int, list[torch.Tensor]] = {}
        self.anchors: dict[int, list[torch.Tensor]] = {}
        self.anchor_task: int | None = None  # online: the task the anchor comes from

    def after_task(self, task: int, buffer: SharedBuffer) -> None:
        entries = buffer.entries(tasks=[task])
        if entries.batch_size[0] == 0:
            return
        dev = self.params[0].device
        fk = diagonal_fisher(self.net, entries.get(FEATURES).to(dev), entries.get(ACTION).to(dev))
        anchor = [p.detach().clone() for p in self.params]
        if self.online:
            old = self.fishers.get(-1)
            self.fishers[-1] = fk if old is None else [self.gamma * o + f for o, f in zip(old, fk, strict=True)]
            self.anchors[-1] = anchor
            self.anchor_task = task
        else:
            self.fishers[task] = fk
            self.anchors[task] = anchor

    def loss_penalty(self, task: int, buffer: SharedBuffer) -> torch.Tensor:
        total = torch.zeros((), device=self.params[0].device)
        if self.online:
            if -1 in self.fishers and self.anchor_task != task:
                total = total + ewc_penalty(self.params, self.fishers[-1], self.anchors[-1], self.ewc_lambda)
            return total
        for k in sorted(self.fishers):
            if k != task:
                total = total + ewc_penalty(self.params, self.fishers[k], self.anchors[k], self.ewc_lambda)
        return total

    def extra_state(self) -> dict:
        return {"fishers": {k: [f.clone() for f in v] for k, v in self.fishers.items()},
                "anchors": {k: [a.clone() for a in v] for k, v in self.anchors.items()},
                "anchor_task": self.anchor_task}

    def load_extra_state(self, state: dict) -> None:
        self.fishers = {int(k): [f.clone() for f in v] for k, v in state["fishers"].items()}
        self.anchors = {int(k): [a.clone() for a in v] for k, v in state["anchors"].items()}
        self.anchor_task = state["anchor_task"]


class OnlineEWC(EWC):
    """Online EWC (Schwarz 2018): :class:`EWC` with ``online=True`` by default."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'Schwarz et al., ICML 2018, "Progress & Compress"'
    trains_on = 'as `ewc`, with one running Fisher (`ewc.gamma`) and the latest anchor'

    name = "ewc_online"

    def __init__(self, net: torch.nn.Module, *, ewc_lambda: float = 100.0, gamma: float = 1.0, **base: Any) -> None:
        super().__init__(net, ewc_lambda=ewc_lambda, online=True, gamma=gamma, **base)
