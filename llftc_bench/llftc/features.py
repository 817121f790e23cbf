"""pi_theta's input vector from a state TensorDict (paper section 4.1 and Table 1).

A feature set is a named tuple of components; its vector is their concatenation in that
order. ``paper`` is Table 1's 3 inputs, the agent's (x, y, z); ``default`` adds the
heading as (cos, sin), because (x, y, z) alone cannot tell the four headings at one spot
apart, yet the right action there depends on which way the robot faces; ``gaze`` adds
the head tilt as well (LookUp/LookDown change only it). Per-object features are left
out on purpose: their size would depend on the scene, and one network serves all scenes.

Two sets read the observation extras of :mod:`llftc_bench.env.observation` (the env must be
built with ``observe=True``; :func:`needs_extras` says which sets need it):

- ``egocentric`` (what a robot would sense, the same kind of input in every room; no world
  position): the ``ranges`` lidar (8 rays), a compass (cos, sin of the heading), the active
  target's position in the robot frame (``target_vec``: ahead, to the left, metres; the goal
  is given as a point, as a PointGoal task's GPS+compass sensor gives it),
  ``target_reachable`` and ``holding`` (1.0 / 0.0). 14 inputs.
- ``egocentric_seen``: the same, but the target's position only once it has been seen in
  this episode (``target_rel``, the last-seen position; 0 before) and a ``target_seen`` flag.
  15 inputs. Single-task pi_theta on the kitchen's apple (finetune, 20 training episodes
  from lattice starts, seed 1000): 0.6 test success, ``egocentric`` 1.0: a reactive MLP does
  not learn to search for an object it has not seen from pi's exploration.
- ``goal`` (goal-conditioned, LIBERO-Goal style: one pose, different goals, different
  actions): ``egocentric``'s inputs (the active sub-goal's target) and the ``goal`` code of
  the active sub-goal (status, object kind, receptacle kind one-hots, 20). 34 inputs. With
  ``default``'s world pose instead of the egocentric inputs, single-task pi_theta learned
  nothing from 20 lattice-start episodes on the kitchen's apple (0.0 test success, seed 1000).
"""
from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict import TensorDictBase

from llftc_bench.env.observation import GOAL, GOAL_DIM, NUM_RAYS, RANGES, SEEN, SEEN_POS, TARGET
from llftc_bench.llftc.registry import FEATURE_SETS
from llftc_bench.sim import state as S

_COMPONENTS: dict[str, Callable[[TensorDictBase], torch.Tensor]] = {
    "x": lambda s: s[S.AGENT_POS][..., 0],
    "y": lambda s: s[S.AGENT_POS][..., 1],
    "z": lambda s: s[S.AGENT_POS][..., 2],
    "cos_heading": lambda s: torch.cos(s[S.HEADING][..., 0]),
    "sin_heading": lambda s: torch.sin(s[S.HEADING][..., 0]),
    "head_tilt": lambda s: s[S.HEAD_TILT][..., 0],
}


def _robot_frame(s: TensorDictBase, key: str) -> torch.Tensor:
    """Row ``target`` of ``key`` (an (N, 3) position key) relative to the robot, in its frame (fwd, left)."""
    t = s[TARGET]
    pos = s[key].gather(-2, t[..., None].expand(*t.shape[:-1], 1, 3))[..., 0, :2]
    d = pos - s[S.AGENT_POS][..., :2]
    c, si = torch.cos(s[S.HEADING]), torch.sin(s[S.HEADING])
    return torch.cat([c * d[..., :1] + si * d[..., 1:], -si * d[..., :1] + c * d[..., 1:]], dim=-1)


def _target_rel(s: TensorDictBase) -> torch.Tensor:
    """The active target's last-seen position relative to the robot, in its frame (fwd, left)."""
    t = s[TARGET]
    pos = s[SEEN_POS].gather(-2, t[..., None].expand(*t.shape[:-1], 1, 3))[..., 0, :2]
    seen = s[SEEN].gather(-1, t)
    d = pos - s[S.AGENT_POS][..., :2]
    c, si = torch.cos(s[S.HEADING]), torch.sin(s[S.HEADING])
    rel = torch.cat([c * d[..., :1] + si * d[..., 1:], -si * d[..., :1] + c * d[..., 1:]], dim=-1)
    return torch.where(seen, rel, torch.zeros_like(rel))


def _flag(key: str) -> Callable[[TensorDictBase], torch.Tensor]:
    return lambda s: s[key].gather(-1, s[TARGET]).to(torch.float32)


#: vector components: name -> (width, function returning (..., width))
_VECTORS: dict[str, Callable[[TensorDictBase], torch.Tensor]] = {
    "ranges": lambda s: s[RANGES],
    "target_rel": _target_rel,
    "target_vec": lambda s: _robot_frame(s, S.OBJECT_POS),
    "target_seen": _flag(SEEN),
    "target_reachable": _flag(S.REACHABLE),
    "holding": lambda s: s[S.HELD].any(-1, keepdim=True).to(torch.float32),
    "goal": lambda s: s[GOAL],
}
#: the components that read observation extras
_EXTRA_COMPONENTS = frozenset({"ranges", "target_rel", "target_vec", "target_seen", "target_reachable", "goal"})

#: widths of the vector components (the scalar ones are 1)
_WIDTHS = {"ranges": NUM_RAYS, "target_rel": 2, "target_vec": 2, "goal": GOAL_DIM}


def _components(name: str) -> tuple[str, ...]:
    try:
        return FEATURE_SETS[name]
    except KeyError:
        raise ValueError(f"unknown feature set {name!r}; expected one of {sorted(FEATURE_SETS)}") from None


def feature_dim(name: str) -> int:
    """Length of feature set ``name``'s vector (pi_theta's ``in_features``)."""
    return sum(_WIDTHS.get(c, 1) for c in _components(name))


def needs_extras(name: str) -> bool:
    """Whether feature set ``name`` reads the env's observation extras (``LLfTCEnv(observe=True)``)."""
    return bool(set(_components(name)) & _EXTRA_COMPONENTS)


def features(state: TensorDictBase, name: str) -> torch.Tensor:
    """Feature set ``name`` of ``state`` as float32, shape ``(*state.batch_size, feature_dim(name))``.

    Works on one state (batch_size ``[]``, result ``(D,)``) and on a stack of states
    (e.g. the buffer's, batch_size ``[B]``, result ``(B, D)``). Unknown ``name``:
    ValueError listing the valid names.
    """
    comps = _components(name)
    if all(c in _COMPONENTS for c in comps):  # the pose sets, as before the vector components
        return torch.stack([_COMPONENTS[c](state).to(torch.float32) for c in comps], dim=-1)
    parts = [_VECTORS[c](state).to(torch.float32) if c in _VECTORS else _COMPONENTS[c](state).to(torch.float32)[..., None]
             for c in comps]
    return torch.cat(parts, dim=-1)
