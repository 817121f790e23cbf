"""Continual-learning methods for pi_theta; all read the one :class:`~llftc_bench.llftc.buffer.SharedBuffer`.

``METHODS`` is the explicit registry (name -> class); :func:`make_method` builds one by name.
Each class documents the paper it follows and where it departs.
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
from llftc_bench.methods.pi_only import PiOnly
from llftc_bench.methods.random import RandomMethod

METHODS: dict[str, type[Method]] = {
    "gem": GEM,
    "finetune": FineTune,
    "ewc": EWC,
    "ewc_online": OnlineEWC,
    "agem": AGEM,
    "er": ER,
    "joint": Joint,
    "pi_only": PiOnly,
    "random": RandomMethod,
}


def make_method(name: str, net: torch.nn.Module, **kwargs: Any) -> Method:
    """Build ``METHODS[name](net, **kwargs)``; ValueError on an unknown name or argument, listing the valid ones."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; expected one of {sorted(METHODS)}; add new ones to METHODS "
                         "in llftc_bench/methods/__init__.py")
    cls = METHODS[name]
    accepted = [p for p in inspect.signature(cls.__init__).parameters if p not in ("self", "net")]
    unknown = sorted(set(kwargs) - set(accepted))
    if unknown:
        raise ValueError(f"method {name!r} got unknown argument(s) {unknown}; it accepts {accepted}")
    return cls(net, **kwargs)


__all__ = ["METHODS", "AGEM", "ER", "EWC", "GEM", "FineTune", "Joint", "Method", "NonFiniteLossError", "OnlineEWC",
           "PiOnly", "RandomMethod", "make_method"]
