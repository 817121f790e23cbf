"""Continual-learning methods: the learning rules that train pi_theta from the shared buffer.

Owns the :class:`~llftc_bench.methods.base.Method` base (the one update step and its
hooks), one module per learning rule (each documents the paper it follows and where it
departs), and the registry :data:`METHODS` (name -> class, the class's module imported on
first use, so listing and checking names imports no torch) with :func:`make_method`, which
builds a method from keyword arguments: the base's (lr, steps, batch_size, seed,
optimizer) plus the method's hyperparameters, the fields of its ``config_section``. A
method is a learning rule only: which policies a run tests, and whether it learns at all
(the ``pi_only`` and ``random`` baselines), is the protocol's business
(:mod:`llftc_bench.protocol.plan`). Adding a method: its module, a line in
:data:`METHODS` (``"name": "llftc_bench.methods.module:Class"``), and its config section (:mod:`llftc_bench.config.sections`) when it has
hyperparameters. May import ``sim`` and ``llftc`` only.
"""
from __future__ import annotations

import importlib
import inspect
from typing import TYPE_CHECKING, Any

from llftc_bench.sim.registry import LazyRegistry

if TYPE_CHECKING:
    import torch

    from llftc_bench.methods.base import Method

#: the learning rules by CLI name, in the order ``--help`` lists them; each class is imported
#: on first use (listing and checking names imports no torch)
METHODS = LazyRegistry({
    "gem": "llftc_bench.methods.gem:GEM",
    "finetune": "llftc_bench.methods.finetune:FineTune",
    "ewc": "llftc_bench.methods.ewc:EWC",
    "ewc_online": "llftc_bench.methods.ewc:OnlineEWC",
    "agem": "llftc_bench.methods.agem:AGEM",
    "er": "llftc_bench.methods.er:ER",
    "joint": "llftc_bench.methods.joint:Joint",
    "single": "llftc_bench.methods.single:Single",
})
#: the classes this package exports, by the module that defines each
_EXPORTS = {"AGEM": "agem", "DivergedError": "base", "ER": "er", "EWC": "ewc", "GEM": "gem", "FineTune": "finetune", "Joint": "joint",
            "Method": "base", "NonFiniteLossError": "base", "OnlineEWC": "ewc", "Single": "single"}


def __getattr__(name: str) -> Any:
    """``from llftc_bench.methods import GEM``: the class, its module imported then (PEP 562)."""
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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


__all__ = ["METHODS", "AGEM", "DivergedError", "ER", "EWC", "GEM", "FineTune", "Joint", "Method", "NonFiniteLossError", "OnlineEWC",
           "Single", "accepted_arguments", "make_method"]
