"""Scene layouts as data: one YAML file per scene under ``configs/scenes/``.

A user adds a scene by writing a file; :func:`load_layout` validates it and every error
names the file, the field, the value and what is allowed. Coordinates are metres in the
room frame (origin at the room centre, +x east, +y north), yaw in degrees CCW from +x.

Example (``configs/scenes/kitchen.yaml``)::

    name: kitchen
    room: [5.0, 4.0]                 # length along x, width along y
    furniture:
      - {name: counter, kind: counter, center: [0.0, 1.65], half_size: [1.2, 0.3], height: 0.9}
      - {name: table, kind: table, center: [0.3, -0.4], half_size: [0.45, 0.35], height: 0.75}
    fridge: {center: [2.15, 1.2], yaw: 180}
    light_switch: {position: [-2.5, -1.0], yaw: 0}
    objects:
      apple: {support: counter, offset: [0.3, 0.0]}
      mug: {support: table, offset: [-0.1, 0.1]}
    robot: {position: [-1.6, -1.2], yaw: 0}
    jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}   # uniform +- jitter of start pose and
                                     # object places; test episodes: +- test_objects (llftc_bench.env.start)
    task: pickup_apple                   # the default goal task, a file in configs/tasks/

Kinds: ``table`` (a top on four legs), ``counter`` (a solid block), ``sofa`` (a solid
block, not a receptacle unless ``receptacle: true``). ``support: fridge`` puts an object on the
fridge's shelf, behind its door.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from llftc_bench.resources import CONFIG_DIR, shipped_path
from llftc_bench.sim.scene.catalog import (
    FIXTURES,
    FRIDGE,
    FURNITURE_KINDS,
    LIGHT_SWITCH,
    PICKABLE_KINDS,
    RESERVED_NAMES,
    Capability,
    SceneObjects,
    fixtures_with,
)

SCENE_DIR = CONFIG_DIR / "scenes"
#: metres: a pickable's place is varied by up to this on each axis in test episodes
#: (``jitter.test_objects``; see :mod:`llftc_bench.env.start`)
DEFAULT_TEST_SPREAD = 0.15


class LayoutError(ValueError):
    """An invalid scene file; the message names the file, the field and the fix."""


@dataclass(frozen=True)
class Furniture:
    name: str
    kind: str
    center: tuple[float, float]
    half_size: tuple[float, float]
    height: float
    yaw: float  # radians
    receptacle: bool


@dataclass(frozen=True)
class Placement:
    support: str
    offset: tuple[float, float]


@dataclass(frozen=True)
class SceneLayout:
    """A validated scene file. Angles are stored in radians."""

    name: str
    room: tuple[float, float]
    furniture: tuple[Furniture, ...]
    fridge_center: tuple[float, float]
    fridge_yaw: float
    switch_position: tuple[float, float]
    switch_yaw: float
    objects: dict[str, Placement]
    robot_position: tuple[float, float]
    robot_yaw: float
    jitter_position: float
    jitter_yaw: float
    test_spread: float  # ``jitter.test_objects``: metres, a pickable's variation in test episodes
    default_goal: str  # the file's ``task``: the name of its default goal task
    source: str

    @property
    def furniture_by_name(self) -> dict[str, Furniture]:
        return {f.name: f for f in self.furniture}

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the room's floor, metres."""
        L, W = self.room
        return (-L / 2, -W / 2, L / 2, W / 2)


class _Reader:
    """Pulls typed fields out of a mapping, collecting every problem before raising."""

    def __init__(self, source: str):
        self.source = source
        self.problems: list[str] = []

    def bad(self, field: str, value: object, expected: str) -> None:
        self.problems.append(f"{field}: got {value!r}, expected {expected}")

    def mapping(self, d: object, field: str, keys: set[str], required: set[str]) -> dict:
        if not isinstance(d, dict):
            self.bad(field, d, "a mapping")
            return {}
        for k in sorted(set(d) - keys):
            self.bad(f"{field}.{k}" if field else k, d[k], f"no such field; allowed: {sorted(keys)}")
        for k in sorted(required - set(d)):
            self.problems.append(f"{field + '.' if field else ''}{k}: missing (required)")
        return d

    def number(self, d: dict, key: str, field: str, default: float | None = None,
               lo: float = -math.inf, hi: float = math.inf) -> float:
        v = d.get(key, default)
        if v is None:
            return 0.0
        if isinstance(v, bool) or not isinstance(v, int | float) or not (lo <= v <= hi):
            self.bad(field, v, f"a number in [{lo}, {hi}]")
            return 0.0
        return float(v)

    def pair(self, d: dict, key: str, field: str, positive: bool = False) -> tuple[float, float]:
        v = d.get(key)
        ok = (isinstance(v, list | tuple) and len(v) == 2
              and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v))
        if ok and positive and min(v) <= 0:
            ok = False
        if not ok:
            self.bad(field, v, "a list of two positive numbers" if positive else "a list of two numbers [x, y]")
            return (0.0, 0.0)
        return (float(v[0]), float(v[1]))

    def string(self, d: dict, key: str, field: str, default: str | None = None) -> str:
        v = d.get(key, default)
        if not isinstance(v, str) or not v:
            self.bad(field, v, "a non-empty string")
            return ""
        return v


_TOP_KEYS = {"name", "room", "furniture", *FIXTURES, "objects", "robot", "jitter", "task"}


def parse_layout(raw: object, source: str = "<layout>") -> SceneLayout:
    """Validate decoded YAML; raise :class:`LayoutError` listing every problem at once."""
    r = _Reader(source)
    top = r.mapping(raw, "", _TOP_KEYS, _TOP_KEYS - {"jitter", "task"})
    name = r.string(top, "name", "name")
    room = r.pair(top, "room", "room", positive=True)
    furniture = []
    items = top.get("furniture", [])
    if not isinstance(items, list):
        r.bad("furniture", items, "a list of furniture mappings")
        items = []
    for i, f in enumerate(items):
        fld = f"furniture[{i}]"
        f = r.mapping(f, fld, {"name", "kind", "center", "half_size", "height", "yaw", "receptacle"},
                      {"name", "kind", "center", "half_size", "height"})
        kind = f.get("kind")
        if kind not in FURNITURE_KINDS:
            r.bad(f"{fld}.kind", kind, f"one of {list(FURNITURE_KINDS)}")
        rec = f.get("receptacle", FURNITURE_KINDS[kind].receptacle if kind in FURNITURE_KINDS else True)
        if not isinstance(rec, bool):
            r.bad(f"{fld}.receptacle", rec, "true or false")
        furniture.append(Furniture(
            r.string(f, "name", f"{fld}.name"), str(kind), r.pair(f, "center", f"{fld}.center"),
            r.pair(f, "half_size", f"{fld}.half_size", positive=True),
            r.number(f, "height", f"{fld}.height", lo=0.05, hi=2.5),
            math.radians(r.number(f, "yaw", f"{fld}.yaw", 0.0)), bool(rec)))
    names = [f.name for f in furniture]
    for n in sorted({n for n in names if names.count(n) > 1}):
        r.bad("furniture", n, "unique furniture names (this one repeats)")
    for n in sorted(set(names) & RESERVED_NAMES):
        r.bad("furniture", n, f"a name other than the reserved {sorted(RESERVED_NAMES)}")
    fridge = r.mapping(top.get(FRIDGE), FRIDGE, {"center", "yaw"}, {"center"})
    switch = r.mapping(top.get(LIGHT_SWITCH), LIGHT_SWITCH, {"position", "yaw"}, {"position"})
    objects: dict[str, Placement] = {}
    objs = r.mapping(top.get("objects"), "objects", set(PICKABLE_KINDS), set())
    containers = fixtures_with(Capability.RECEPTACLE)
    supports = set(names) | set(containers)
    for obj, place in objs.items():
        if obj not in PICKABLE_KINDS:
            continue
        p = r.mapping(place, f"objects.{obj}", {"support", "offset"}, {"support"})
        on = p.get("support")
        if on not in supports:
            r.bad(f"objects.{obj}.support", on, f"a piece of furniture or {' or '.join(map(repr, containers))}: one of {sorted(supports)}")
        off = r.pair(p, "offset", f"objects.{obj}.offset") if "offset" in p else (0.0, 0.0)
        objects[obj] = Placement(str(on), off)
    robot = r.mapping(top.get("robot"), "robot", {"position", "yaw"}, {"position"})
    jitter = r.mapping(top.get("jitter", {}), "jitter", {"position", "yaw", "test_objects"}, set())
    layout = SceneLayout(
        name=name, room=room, furniture=tuple(furniture),
        fridge_center=r.pair(fridge, "center", f"{FRIDGE}.center"),
        fridge_yaw=math.radians(r.number(fridge, "yaw", f"{FRIDGE}.yaw", 0.0)),
        switch_position=r.pair(switch, "position", f"{LIGHT_SWITCH}.position"),
        switch_yaw=math.radians(r.number(switch, "yaw", f"{LIGHT_SWITCH}.yaw", 0.0)),
        objects=objects,
        robot_position=r.pair(robot, "position", "robot.position"),
        robot_yaw=math.radians(r.number(robot, "yaw", "robot.yaw", 0.0)),
        jitter_position=r.number(jitter, "position", "jitter.position", 0.05, lo=0.0, hi=0.5),
        jitter_yaw=math.radians(r.number(jitter, "yaw", "jitter.yaw", 8.6, lo=0.0, hi=45.0)),
        test_spread=r.number(jitter, "test_objects", "jitter.test_objects", DEFAULT_TEST_SPREAD, lo=0.0, hi=1.0),
        default_goal=r.string(top, "task", "task", "pickup_apple"),
        source=source,
    )
    if not r.problems:
        _check_geometry(layout, r)
    if r.problems:
        raise LayoutError(f"{source}: invalid scene file:\n  " + "\n  ".join(r.problems))
    return layout


def _check_geometry(layout: SceneLayout, r: _Reader) -> None:
    """Everything must stand inside the room."""
    xmin, ymin, xmax, ymax = layout.bounds

    def inside(field: str, p: tuple[float, float], margin: float = 0.0) -> None:
        if not (xmin + margin <= p[0] <= xmax - margin and ymin + margin <= p[1] <= ymax - margin):
            r.bad(field, list(p), f"a point inside the room x in [{xmin + margin}, {xmax - margin}], "
                                  f"y in [{ymin + margin}, {ymax - margin}]")

    for i, f in enumerate(layout.furniture):
        inside(f"furniture[{i}].center", f.center)
    inside(f"{FRIDGE}.center", layout.fridge_center)
    inside(f"{LIGHT_SWITCH}.position", layout.switch_position)
    inside("robot.position", layout.robot_position, margin=0.35)


def load_layout(name_or_path: str | Path) -> SceneLayout:
    """Load a scene by name (``kitchen`` -> ``configs/scenes/kitchen.yaml``) or by path (a
    ``configs/...`` path names the shipped file from any directory, e.g. the suites' variant
    ``configs/scenes/variants/dining_sideboard.yaml``)."""
    p = shipped_path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = SCENE_DIR / f"{name_or_path}.yaml"
    if not p.exists():
        shipped = sorted(q.stem for q in SCENE_DIR.glob("*.yaml"))
        raise LayoutError(f"scene {str(name_or_path)!r}: no file {p}; shipped scenes: {shipped}, "
                          f"or pass the path of your own .yaml file")
    try:
        raw = yaml.safe_load(p.read_text())
    except yaml.YAMLError as e:
        raise LayoutError(f"{p}: not valid YAML: {e}") from None
    except (OSError, UnicodeDecodeError, RecursionError) as e:  # a folder, unreadable, binary
        raise LayoutError(f"{p}: cannot be read as a scene file ({type(e).__name__}: {e}); expected a YAML "
                          "scene layout, e.g. configs/scenes/kitchen.yaml") from None
    return parse_layout(raw, str(p))


def shipped_scenes() -> list[str]:
    """Names of the scene files under ``configs/scenes/``."""
    return sorted(q.stem for q in SCENE_DIR.glob("*.yaml"))


#: the fridge's body (width, depth, height) and its shelf's height, metres
FRIDGE_W, FRIDGE_D, FRIDGE_H, FRIDGE_SHELF = 0.7, 0.6, 1.2, 0.75


def footprints(layout: SceneLayout) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """(centre xy, half size xy, yaw) of every static thing standing on the floor: the
    furniture in file order, then the fridge's body."""
    boxes = [(np.asarray(f.center, float), np.asarray(f.half_size, float), f.yaw) for f in layout.furniture]
    boxes.append((np.asarray(layout.fridge_center, float), np.array([FRIDGE_D / 2, FRIDGE_W / 2]),
                  layout.fridge_yaw))
    return boxes


def scene_objects(layout: SceneLayout) -> SceneObjects:
    """The :class:`SceneObjects` of a scene file (nothing is built)."""
    receptacles = (*(f.name for f in layout.furniture if f.receptacle), *fixtures_with(Capability.RECEPTACLE))
    return SceneObjects(
        names=(*layout.objects, *FIXTURES, *(f.name for f in layout.furniture)),
        pickable=frozenset(layout.objects),
        openable=frozenset(fixtures_with(Capability.OPENABLE)),
        toggleable=frozenset(fixtures_with(Capability.TOGGLEABLE)),
        receptacles=frozenset(receptacles), receptacle_names=receptacles)
