"""pi_theta's input vector from a state TensorDict (paper section 4.1 and Table 1).

A feature set is a named tuple of components; its vector is their concatenation in that
order. ``paper`` is Table 1's 3 inputs, the agent's (x, y, z); ``default`` adds the
heading as (cos, sin), because (x, y, z) alone cannot tell the four headings at one spot
apart, yet the right action there depends on which way the robot faces; ``gaze`` adds
the head tilt as well (LookUp/LookDown change only it). Per-object features are left
out on purpose: their size would depend on the scene, and one network serves all scenes.
"""
from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict import TensorDictBase

from llftc_bench.sim import state as S

_COMPONENTS: dict[str, Callable[[TensorDictBase], torch.Tensor]] = {
    "x": lambda s: s[S.AGENT_POS][..., 0],
    "y": lambda s: s[S.AGENT_POS][..., 1],
    "z": lambda s: s[S.AGENT_POS][..., 2],
    "cos_heading": lambda s: torch.cos(s[S.HEADING][..., 0]),
    "sin_heading": lambda s: torch.sin(s[S.HEADING][..., 0]),
    "head_tilt": lambda s: s[S.HEAD_TILT][..., 0],
}

#: name -> components, in vector order
FEATURE_SETS: dict[str, tuple[str, ...]] = {
    "paper": ("x", "y", "z"),
    "default": ("x", "y", "z", "cos_heading", "sin_heading"),
    "gaze": ("x", "y", "z", "cos_heading", "sin_heading", "head_tilt"),
}


def _components(name: str) -> tuple[str, ...]:
    try:
        return FEATURE_SETS[name]
    except KeyError:
        raise ValueError(f"unknown feature set {name!r}; expected one of {sorted(FEATURE_SETS)}") from None


def feature_dim(name: str) -> int:
    """Length of feature set ``name``'s vector (pi_theta's ``in_features``)."""
    return len(_components(name))


def features(state: TensorDictBase, name: str) -> torch.Tensor:
    """Feature set ``name`` of ``state`` as float32, shape ``(*state.batch_size, feature_dim(name))``.

    Works on one state (batch_size ``[]``, result ``(D,)``) and on a stack of states
    (e.g. the buffer's, batch_size ``[B]``, result ``(B, D)``). Unknown ``name``:
    ValueError listing the valid names.
    """
    comps = _components(name)
    return torch.stack([_COMPONENTS[c](state).to(torch.float32) for c in comps], dim=-1)
