"""Where a test episode starts: a start pose drawn over the room's reachable lattice.

Two start modes (``LLfTCEnv.reset(seed=s, start=...)``):

- ``jitter`` (training, and every episode before this module): the layout's robot pose
  with the seed's +- ``jitter.position`` / ``jitter.yaw``, each pickable at its offset
  +- ``jitter.position`` (so a deterministic greedy policy sees near-copies of one episode).
- ``lattice`` (test episodes): the start position is a free point of the
  reachable-positions lattice (:class:`~llftc_bench.env.navgrid.NavGrid` built from the
  layout's robot pose) that is connected to the layout's start by lattice moves, drawn
  uniformly from the episode seed; the heading is the layout's yaw plus a multiple of 90
  degrees, also drawn (so the pose is on the same lattice the discrete moves walk). Each
  pickable's place on its support is its offset +- ``jitter.test_objects`` metres (a
  layout field, default :data:`~llftc_bench.sim.scene.layout.DEFAULT_TEST_SPREAD`), kept a
  margin inside the support's top, apart from other objects on the same support; on the
  fridge's shelf only +- ``jitter.position`` (a reach into the fridge has little room).

The draw uses its own generator seeded with ``(seed, LATTICE_STREAM)``: the same seed
gives the same pose in every env of the scene and in every row and method (paired tests).
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np

from llftc_bench.env.navgrid import NEIGHBOURS, Cell, NavGrid
from llftc_bench.sim.scene.layout import SceneLayout

START_MODES = ("jitter", "lattice")
LATTICE_STREAM = 7919  # a fixed second key of the draw's generator, apart from other uses of the seed


def reachable_cells(grid: NavGrid, start: Cell = (0, 0)) -> list[Cell]:
    """The free cells connected to ``start`` by lattice moves (breadth-first), sorted."""
    if start not in grid.free:
        return sorted(grid.free)
    seen = {start}
    q = deque([start])
    while q:
        u = q.popleft()
        for di, dj in NEIGHBOURS:
            v = (u[0] + di, u[1] + dj)
            if v in grid.free and v not in seen:
                seen.add(v)
                q.append(v)
    return sorted(seen)


#: per (layout, move step): the layout and the world positions of its reachable cells, in
#: :func:`reachable_cells` order. A layout is immutable and every episode of a run draws from the
#: same lattice, so it is computed once per layout (a layout holds a dict: not hashable, hence its id,
#: with the layout kept beside the result so that an id reused by another object is not mistaken)
_REACHABLE: dict[tuple[int, float], tuple[SceneLayout, list[tuple[float, float]]]] = {}


def reachable_starts(layout: SceneLayout, move_step: float) -> list[tuple[float, float]]:
    """The world positions of the lattice cells reachable from ``layout``'s start, sorted by cell."""
    key = (id(layout), float(move_step))
    hit = _REACHABLE.get(key)
    if hit is None or hit[0] is not layout:
        grid = NavGrid(layout, (*layout.robot_position, layout.robot_yaw), move_step)
        hit = (layout, [grid.world(c) for c in reachable_cells(grid)])
        _REACHABLE[key] = hit
    return hit[1]


def lattice_start(layout: SceneLayout, move_step: float, seed: int) -> tuple[float, float, float]:
    """The start pose (x, y, yaw) of a ``lattice`` episode with ``seed`` (see the module docstring)."""
    starts = reachable_starts(layout, move_step)
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, LATTICE_STREAM])
    x, y = starts[int(rng.integers(len(starts)))]
    yaw = layout.robot_yaw + int(rng.integers(4)) * math.pi / 2
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    return x, y, yaw



def reset_options(start: str, layout: SceneLayout, move_step: float, seed: int) -> dict | None:
    """The scene's reset options of an episode started the ``start`` way (module docstring):
    None for ``jitter``; for ``lattice`` the drawn start pose and the objects' test spread."""
    if start not in START_MODES:
        raise ValueError(f"start={start!r}: expected one of {list(START_MODES)} (jitter: the layout's start "
                         "+- its jitter, for training; lattice: a test episode's start, llftc_bench.env.start)")
    if start == "jitter":
        return None
    return {"start_pose": lattice_start(layout, move_step, seed), "object_spread": layout.test_spread}


__all__ = ["LATTICE_STREAM", "START_MODES", "lattice_start", "reachable_cells", "reachable_starts", "reset_options"]
