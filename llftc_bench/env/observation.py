"""Observation extras: state keys beyond perception, for pi_theta's egocentric and goal features.

:class:`~llftc_bench.env.llftc_env.LLfTCEnv` built with ``observe=True`` adds these keys to
every state it reads (after the sub-goal has advanced), so a feature set of
:mod:`llftc_bench.llftc.features` stays a function of the state TensorDict alone, the
lookahead's snapshot/restore carries them, and the greedy actor's ``decision_key`` sees them:

==============  ========  =====  ==================================================================
key             shape     dtype  meaning
==============  ========  =====  ==================================================================
``ranges``      (K,)      f32    a 2-D lidar: the distance (m) from the base centre along K rays at
                                 headings ``yaw + 2 pi k / K`` (k = 0: straight ahead, then CCW) to
                                 the first room wall or floor footprint (furniture boxes and the
                                 fridge body, the obstacles of :mod:`.navgrid`), at most
                                 :data:`MAX_RANGE`; computed analytically from the layout
``goal``        (G,)      f32    the active sub-goal: one-hot of its status (:class:`Status` order),
                                 of its object's catalog kind and of its receptacle's kind
                                 (all zero without one), kinds in :data:`GOAL_KINDS` order
``target``      (1,)      i64    index (into ``object_names``) of the active sub-goal's target
``seen``        (N,)      bool   the object has been visible at some state of this episode
``seen_pos``    (N, 3)    f32    its ``object_pos`` when it was last visible (0 where never seen)
==============  ========  =====  ==================================================================

``seen``/``seen_pos`` are the episode's memory: each state's are the previous state's
updated by its ``visible`` flags, and a reset starts from nothing. The goal code has the
same length in every scene (one network serves every task); a scene with two receptacles
of one kind would give two Put goals one code (no shipped suite has such a pair).
"""
from __future__ import annotations

import math

import numpy as np
import torch
from tensordict import TensorDict

from llftc_bench.sim import state as S
from llftc_bench.sim.goals import Status, SubGoal
from llftc_bench.sim.scene.catalog import FIXTURES, FURNITURE_KINDS, PICKABLE_KINDS
from llftc_bench.sim.scene.layout import SceneLayout, footprints

RANGES, GOAL, TARGET, SEEN, SEEN_POS = "ranges", "goal", "target", "seen", "seen_pos"
EXTRA_KEYS = (RANGES, GOAL, TARGET, SEEN, SEEN_POS)
#: rays of the lidar, and its range (m)
NUM_RAYS = 8
MAX_RANGE = 3.0
#: the catalog kinds a goal code names, in code order
GOAL_KINDS: tuple[str, ...] = (*PICKABLE_KINDS, *FIXTURES, *FURNITURE_KINDS)
STATUSES: tuple[Status, ...] = tuple(Status)
GOAL_DIM = len(STATUSES) + 2 * len(GOAL_KINDS)


def ray_ranges(boxes, bounds: tuple[float, float, float, float], x: float, y: float, yaw: float,
               num_rays: int = NUM_RAYS, max_range: float = MAX_RANGE) -> np.ndarray:
    """Distances along ``num_rays`` rays from (x, y) (see ``ranges``): the slab test against
    each box ``(centre, half size, yaw)`` and the room's walls ``bounds``."""
    out = np.empty(num_rays, dtype=np.float32)
    x0, y0, x1, y1 = bounds
    for k in range(num_rays):
        a = yaw + 2 * math.pi * k / num_rays
        dx, dy = math.cos(a), math.sin(a)
        best = max_range
        for wall, d in ((x1 - x, dx), (x0 - x, dx), (y1 - y, dy), (y0 - y, dy)):
            if abs(d) > 1e-12 and wall / d > 0:
                best = min(best, wall / d)
        for c, h, byaw in boxes:
            cb, sb = math.cos(byaw), math.sin(byaw)
            px, py = x - c[0], y - c[1]
            o = (cb * px + sb * py, -sb * px + cb * py)  # origin and direction in the box frame
            v = (cb * dx + sb * dy, -sb * dx + cb * dy)
            lo, hi = -math.inf, math.inf
            for oi, vi, hi_ in ((o[0], v[0], h[0]), (o[1], v[1], h[1])):
                if abs(vi) < 1e-12:
                    if abs(oi) > hi_:
                        lo, hi = math.inf, -math.inf
                    continue
                t1, t2 = (-hi_ - oi) / vi, (hi_ - oi) / vi
                lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
            if lo <= hi and hi >= 0:
                best = min(best, max(lo, 0.0))
        out[k] = best
    return out


def goal_code(goal: SubGoal, kind_of: dict[str, str]) -> np.ndarray:
    """The ``goal`` key of sub-goal ``goal``; ``kind_of`` maps object names to catalog kinds."""
    code = np.zeros(GOAL_DIM, dtype=np.float32)
    code[STATUSES.index(goal.status)] = 1.0
    code[len(STATUSES) + GOAL_KINDS.index(kind_of[goal.object])] = 1.0
    if goal.receptacle is not None:
        code[len(STATUSES) + len(GOAL_KINDS) + GOAL_KINDS.index(kind_of[goal.receptacle])] = 1.0
    return code


def kinds(layout: SceneLayout) -> dict[str, str]:
    """Object name -> catalog kind for every object of ``layout``."""
    return {**{n: n for n in (*layout.objects, *FIXTURES)}, **{f.name: f.kind for f in layout.furniture}}


class Observer:
    """Adds the extra keys to the states of one scene (see the module docstring)."""

    def __init__(self, layout: SceneLayout, object_names: tuple[str, ...]):
        self.boxes = footprints(layout)
        self.bounds = layout.bounds
        self.kind_of = kinds(layout)
        self.names = object_names

    def extend(self, state: TensorDict, previous: TensorDict | None, subgoal: SubGoal) -> TensorDict:
        """``state`` with the extra keys; ``previous``: the state before (None at a reset)."""
        x, y = (float(v) for v in state[S.AGENT_POS][:2])
        yaw = float(state[S.HEADING][0])
        vis = state[S.VISIBLE]
        if previous is None or SEEN not in previous.keys():
            seen, seen_pos = vis.clone(), torch.where(vis[:, None], state[S.OBJECT_POS], 0.0)
        else:
            seen = previous[SEEN] | vis
            seen_pos = torch.where(vis[:, None], state[S.OBJECT_POS], previous[SEEN_POS])
        out = state.clone(recurse=False)
        out.update({
            RANGES: torch.from_numpy(ray_ranges(self.boxes, self.bounds, x, y, yaw)),
            GOAL: torch.from_numpy(goal_code(subgoal, self.kind_of)),
            TARGET: torch.tensor([self.names.index(subgoal.target)], dtype=torch.int64),
            SEEN: seen, SEEN_POS: seen_pos,
        })
        return out


__all__ = ["EXTRA_KEYS", "GOAL", "GOAL_DIM", "GOAL_KINDS", "MAX_RANGE", "NUM_RAYS", "Observer", "RANGES",
           "SEEN", "SEEN_POS", "TARGET", "goal_code", "ray_ranges"]
