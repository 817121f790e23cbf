"""Continual-learning methods: the learning rules that train pi_theta from the shared buffer.

Owns the :class:`~llftc_bench.methods.base.Method` base (the one update step and its
hooks), one module per learning rule (each documents the paper it follows and where it
departs), and the registry :data:`METHODS` (name -> class) with :func:`make_method`, which
builds a method from keyword arguments: the base's (lr, steps, batch_size, seed,
optimizer) plus the method's hyperparameters, the fields of its ``config_section``. A
method is a learning rule only: which policies a run tests, and whether it learns at all
(the ``pi_only`` and ``random`` baselines), is the protocol's business
(:mod:`llftc_bench.protocol.plan`). Adding a method: its module, a line in
:data:`METHODS`, and its config section (:mod:`llftc_bench.config.sections`) when it has
hyperparameters. May import ``sim`` and ``llftc`` only.
"""
from __future__ import annotations

import inspect
from typing import Any

import torch

from llftc_bench.methods.agem import AGEM
from llftc_bench.methods.base import Method, NonFiniteLossError
from llftc_bench.methods.er import ER
from llftc_bench.methods.ewc import EWC, OnlineEWC
from llftc_bench.methods.finetune import FineTune
from llftc_bench.methods.gem import GEM
from llftc_bench.methods.joint import Joint
from llftc_bench.methods.single import Single

#: the learning rules by CLI name, in the order ``--help`` lists them
METHODS: dict[str, type[Method]] = {
    "gem": GEM,
    "finetune": FineTune,
    "ewc": EWC,
    "ewc_online": OnlineEWC,
    "agem": AGEM,
    "er": ER,
    "joint": Joint,
    "single": Single,
}


def accepted_arguments(cls: type[Method]) -> list[str]:
    """The keyword arguments ``cls`` takes besides ``net``: its own and those of every
    constructor it passes ``**base`` on to, up to :class:`Method`'s."""
    names: list[str] = []
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(vars(klass)["__init__"]).parameters.values()
        names += [p.name for p in params if p.name not in ("self", "net") and p.kind not in
                  (p.VAR_KEYWORD, p.VAR_POSITIONAL) and p.name not in names]
        if not any(p.kind is p.VAR_KEYWORD for p in params):
            break
    return names


def make_method(name: str, net: torch.nn.Module, **kwargs: Any) -> Method:
    """Build ``METHODS[name](net, **kwargs)``; ValueError on an unknown name or argument, listing the valid ones."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; expected one of {sorted(METHODS)}; add new ones to METHODS "
                         "in llftc_bench/methods/__init__.py")
    cls = METHODS[name]
    accepted = accepted_arguments(cls)
    unknown = sorted(set(kwargs) - set(accepted))
    if unknown:
        raise ValueError(f"method {name!r} got unknown argument(s) {unknown}; it accepts {accepted}")
    return cls(net, **kwargs)


__all__ = ["METHODS", "AGEM", "ER", "EWC", "GEM", "FineTune", "Joint", "Method", "NonFiniteLossError", "OnlineEWC",
           "Single", "accepted_arguments", "make_method"]
