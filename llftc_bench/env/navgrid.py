"""The reachable positions of a room: a lattice of free base positions (AI2-THOR's
``GetReachablePositions``, which the paper's state abstraction relies on, section 3.1).

The lattice is the one the discrete moves walk on: the start position plus integer
multiples of ``step`` along the start heading and across it. A lattice point is free
when a disk of ``robot_radius`` around it lies inside the walls and outside every
piece of furniture's and fixture's footprint (:func:`~llftc_bench.sim.scene.layout.footprints`; rectangles,
inflated by the radius: conservative at their corners). It is computed from the layout
alone (no simulation), so it costs microseconds; moves between free points can still be
blocked in the simulator (a held object, the open fridge door), which the policy learns
as it goes (:meth:`NavGrid.block`).
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np

from llftc_bench.sim.scene.layout import SceneLayout, footprints

ROBOT_RADIUS = 0.33  # m: Fetch's base (about 0.28 m) plus a margin for the tucked arm and sway

Cell = tuple[int, int]
NEIGHBOURS: tuple[Cell, ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))  # ahead, left, back, right of the start heading


class NavGrid:
    """Free lattice points of ``layout`` for a robot starting at ``start`` (x, y, yaw)."""

    def __init__(self, layout: SceneLayout, start: tuple[float, float, float], step: float,
                 robot_radius: float = ROBOT_RADIUS):
        self.origin = np.array(start[:2], dtype=float)
        self.yaw0 = float(start[2])
        self.step = float(step)
        self.r = float(robot_radius)
        c, s = math.cos(self.yaw0), math.sin(self.yaw0)
        self.axes = np.array([[c, s], [-s, c]])  # rows: lattice i and j directions
        self.boxes = footprints(layout)
        self.bounds = layout.bounds
        L = max(layout.room) / self.step + 2
        n = int(math.ceil(L))
        # every lattice point's world position at once: world()'s arithmetic, element by element
        ij = np.array([(i, j) for i in range(-n, n + 1) for j in range(-n, n + 1)])
        xy = (self.origin + (ij[:, :1] * self.step) * self.axes[0] + (ij[:, 1:] * self.step) * self.axes[1]).tolist()
        self._world: dict[Cell, tuple[float, float]] = {(int(i), int(j)): (p[0], p[1])
                                                        for (i, j), p in zip(ij.tolist(), xy, strict=True)}
        free = self._free_mask(np.array(xy))
        self.free: set[Cell] = {c for c, ok in zip(self._world, free.tolist(), strict=True) if ok}
        self.blocked_edges: set[tuple[Cell, Cell]] = set()

    def world(self, cell: Cell) -> tuple[float, float]:
        known = self._world.get(cell)
        if known is not None:
            return known
        p = self.origin + cell[0] * self.step * self.axes[0] + cell[1] * self.step * self.axes[1]
        return float(p[0]), float(p[1])

    def cell_of(self, x: float, y: float) -> Cell:
        d = (np.array([x, y]) - self.origin) / self.step
        return int(round(float(d @ self.axes[0]))), int(round(float(d @ self.axes[1])))

    def is_free(self, x: float, y: float) -> bool:
        x0, y0, x1, y1 = self.bounds
        r = self.r
        if not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
            return False
        for c, h, yaw in self.boxes:
            cy, sy = math.cos(yaw), math.sin(yaw)
            dx, dy = x - c[0], y - c[1]
            lx, ly = cy * dx + sy * dy, -sy * dx + cy * dy
            if abs(lx) <= h[0] + r and abs(ly) <= h[1] + r:
                return False
        return True

    def _free_mask(self, xy: np.ndarray) -> np.ndarray:
        """:meth:`is_free` of many points (rows of ``xy``) at once, with its arithmetic."""
        x, y = xy[:, 0], xy[:, 1]
        x0, y0, x1, y1 = self.bounds
        r = self.r
        ok = (x0 + r <= x) & (x <= x1 - r) & (y0 + r <= y) & (y <= y1 - r)
        for c, h, yaw in self.boxes:
            cy, sy = math.cos(yaw), math.sin(yaw)
            dx, dy = x - c[0], y - c[1]
            lx, ly = cy * dx + sy * dy, -sy * dx + cy * dy
            ok &= ~((np.abs(lx) <= h[0] + r) & (np.abs(ly) <= h[1] + r))
        return ok

    def block(self, a: Cell, b: Cell) -> None:
        """A move from ``a`` to ``b`` was blocked in the simulator: never plan it again."""
        self.blocked_edges.add((a, b))

    def path(self, start: Cell, goal: Cell) -> list[Cell] | None:
        """Shortest lattice path (breadth-first) from ``start`` to ``goal`` over free points,
        ``start`` excluded; None if unreachable."""
        if goal not in self.free:
            return None
        prev: dict[Cell, Cell | None] = {start: None}
        q = deque([start])
        while q:
            u = q.popleft()
            if u == goal:
                out = []
                while u != start:
                    out.append(u)
                    u = prev[u]
                return out[::-1]
            for di, dj in NEIGHBOURS:
                v = (u[0] + di, u[1] + dj)
                if v in self.free and v not in prev and (u, v) not in self.blocked_edges:
                    prev[v] = u
                    q.append(v)
        return None

    def sample(self, rng: np.random.Generator) -> Cell:
        cells = sorted(self.free)
        return cells[int(rng.integers(len(cells)))]
