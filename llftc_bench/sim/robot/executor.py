"""Discrete actions in the spirit of AI2-THOR, executed by Fetch's drives in PhysX.

:class:`ActionExecutor` runs one verb of :mod:`llftc_bench.sim.actions.vocabulary` on a
:class:`~llftc_bench.sim.scene.household.HouseholdScene` and reports an
:class:`ActionResult` (success and, on failure, why). A blocked or impossible action
leaves the world as it was (AI2-THOR's semantics): every action that moves something
snapshots the simulator first and restores it on failure.

The executor decides whether an action can happen (from the object catalog's
capabilities, visibility and reachability) and where it goes; it holds one navigation
backend (:mod:`.navigation`: ``physical`` or ``teleport``) and one grasp backend
(:mod:`.grasp`: ``magic`` or ``physical``) that carry the motion out. :meth:`ActionExecutor.using`
swaps them for the length of a ``with`` block (the planner searches with ``teleport``).

Its components: the robot's drives in PhysX (:class:`~llftc_bench.sim.robot.drive.FetchDrive`,
``drive``) and the scene's snapshots (:class:`~llftc_bench.sim.robot.undo.SceneUndo`, ``undo``).
The backends get these two, not the executor.
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from llftc_bench.sim.actions.vocabulary import TAKES_OBJECT, Action
from llftc_bench.sim.perception import Perception
from llftc_bench.sim.robot.backends import GRASP_BACKENDS, NAVIGATION_BACKENDS
from llftc_bench.sim.robot.drive import ActionResult, FetchDrive
from llftc_bench.sim.robot.fetch import HEAD_TILT_LIMITS
from llftc_bench.sim.robot.grasp import GraspBackend
from llftc_bench.sim.robot.navigation import NavigationBackend
from llftc_bench.sim.robot.undo import SceneUndo, Snapshot
from llftc_bench.sim.scene.assets import DOOR_OPEN_ANGLE
from llftc_bench.sim.scene.household import HouseholdScene

__all__ = ["ActionExecutor"]

MOVES = {Action.MoveAhead: 0.0, Action.MoveBack: math.pi, Action.MoveLeft: math.pi / 2,
         Action.MoveRight: -math.pi / 2}


def _check_steps(move_step: float, rotate_degrees: float, look_degrees: float) -> None:
    if not (0 < move_step <= 1.0) or not (0 < rotate_degrees <= 180) or not (0 < look_degrees <= 90):
        raise ValueError(f"move_step={move_step} (0, 1] m, rotate_degrees={rotate_degrees} (0, 180], "
                         f"look_degrees={look_degrees} (0, 90]: a value is out of range")


class ActionExecutor:
    """Executes discrete actions on a scene.

    Args:
        sim_env: the unwrapped ManiSkill env of the scene (control mode ``discrete``).
        perception: its :class:`Perception` (visibility and reachability decide interactions).
        navigation, grasp: names of :data:`NAVIGATION_BACKENDS` (``"physical"``, ``"teleport"``) and
            :data:`GRASP_BACKENDS` (``"magic"``, ``"physical"``); the attributes of the same names
            are the backends in use, ``drive`` and ``undo`` the components they act with.
        move_step, rotate_degrees, look_degrees: metres per MoveAhead/Back/Left/Right, degrees
            per RotateLeft/Right and per LookUp/Down (AI2-THOR: 0.25, 90, 30).
    """

    def __init__(self, sim_env: HouseholdScene, perception: Perception, navigation: str = "physical",
                 grasp: str = "magic", move_step: float = 0.25, rotate_degrees: float = 90.0,
                 look_degrees: float = 30.0):
        _check_steps(move_step, rotate_degrees, look_degrees)
        self.sim_env, self.perception = sim_env, perception
        self.drive = FetchDrive(sim_env, perception.robot_entities)
        self.undo = SceneUndo(sim_env, self.drive)
        self.move_step, self.rotate = move_step, math.radians(rotate_degrees)
        self.look = math.radians(look_degrees)
        self._backends: dict[str, NavigationBackend | GraspBackend] = {}
        self.navigation: NavigationBackend = self._backend("navigation", navigation)
        self.grasp: GraspBackend = self._backend("grasp", grasp)
        self.reset()

    # ------------------------------------------------------------------ backends
    def _backend(self, kind: str, name: str) -> NavigationBackend | GraspBackend:
        """The executor's backend ``name`` of ``kind`` (``navigation``/``grasp``), built once."""
        registry = NAVIGATION_BACKENDS if kind == "navigation" else GRASP_BACKENDS
        if name not in registry:
            raise ValueError(f"{kind}={name!r}: expected one of {list(registry)}")
        key = f"{kind}:{name}"
        if key not in self._backends:
            self._backends[key] = registry[name](self.drive, self.undo)
        return self._backends[key]

    @contextmanager
    def using(self, *, navigation: str | None = None, grasp: str | None = None) -> Iterator[ActionExecutor]:
        """Use the named backends inside a ``with`` block; the previous ones are back
        afterwards, also when the block raises. ``None`` keeps the current one."""
        before = self.navigation, self.grasp
        new_nav = self._backend("navigation", navigation) if navigation is not None else self.navigation
        new_grasp = self._backend("grasp", grasp) if grasp is not None else self.grasp
        self.navigation, self.grasp = new_nav, new_grasp
        try:
            yield self
        finally:
            self.navigation, self.grasp = before

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Call after the scene's reset: the nominal pose is the start pose."""
        self.drive.reset_targets()

    @property
    def nominal(self) -> tuple[float, float, float]:
        """The robot's nominal base pose (x, y, yaw): the grid pose the last move reached."""
        return self.drive.nominal

    def snapshot(self) -> Snapshot:
        return self.undo.snapshot()

    def restore(self, snap: Snapshot) -> None:
        """Put the scene and the executor back as ``snap`` has them (:class:`~.undo.SceneUndo`)."""
        self.undo.restore(snap)

    # ------------------------------------------------------------------ dispatch
    def execute(self, verb: Action, obj: int = -1) -> ActionResult:
        """Run one action; ``obj`` indexes ``sim_env.object_names`` (ignored by verbs
        without an object)."""
        self.drive.start_action()
        verb = Action(verb)
        name = None
        if verb in TAKES_OBJECT:
            names = self.sim_env.object_names
            if not 0 <= obj < len(names):
                return self.drive.finish(False, f"{verb.name} needs an object index in [0, {len(names)}), got {obj}")
            name = names[obj]
        if verb is Action.Done:
            return self.drive.finish(True)
        if verb in MOVES:
            return self.move(MOVES[verb])
        if verb in (Action.RotateLeft, Action.RotateRight):
            return self.turn(self.rotate if verb is Action.RotateLeft else -self.rotate)
        if verb in (Action.LookUp, Action.LookDown):
            return self.tilt(-self.look if verb is Action.LookUp else self.look)
        if verb is Action.PickupObject:
            return self.pickup(name)
        if verb is Action.PutObject:
            return self.put(name)
        if verb is Action.DropHandObject:
            return self.drop()
        if verb in (Action.OpenObject, Action.CloseObject):
            return self.open_close(name, verb is Action.OpenObject)
        return self.toggle(name, verb is Action.ToggleObjectOn)

    # ------------------------------------------------------------------ navigation
    def move(self, direction: float) -> ActionResult:
        """Translate ``move_step`` along ``direction`` (rad, relative to the heading)."""
        x0, y0, yaw0 = self.drive.nominal
        tx = x0 + self.move_step * math.cos(yaw0 + direction)
        ty = y0 + self.move_step * math.sin(yaw0 + direction)
        return self.navigation.go(tx, ty, yaw0, max(1, math.ceil(self.move_step / 0.1)))

    def turn(self, angle: float) -> ActionResult:
        x0, y0, yaw0 = self.drive.nominal
        return self.navigation.go(x0, y0, yaw0 + angle, max(1, math.ceil(abs(angle) / math.radians(15))))

    def tilt(self, delta: float) -> ActionResult:
        """LookUp (delta < 0) / LookDown (delta > 0) within the head's joint limits."""
        cur = self.drive.body_target[1]
        new = min(max(cur + delta, HEAD_TILT_LIMITS[0]), HEAD_TILT_LIMITS[1])
        if abs(new - cur) < 1e-6:
            return self.drive.finish(False, "head tilt at its limit")
        self.drive.body_target[1] = new
        self.drive.apply_targets()
        return self.navigation.tilt_head(new)

    # ------------------------------------------------------------------ interactions
    def _interactable(self, name: str) -> str:
        """'' if ``name`` is visible and reachable, else why not."""
        if not self.perception.visible(name):
            return f"{name} is not visible"
        if not self.perception.reachable(name, True):
            return f"{name} is not reachable"
        return ""

    def pickup(self, name: str) -> ActionResult:
        sim = self.sim_env
        if sim.held is not None:
            return self.drive.finish(False, f"the hand already holds {sim.held}")
        if name not in sim.pickables:
            return self.drive.finish(False, f"{name} cannot be picked up (pickable: {list(sim.pickables)})")
        why = self._interactable(name)
        if why:
            return self.drive.finish(False, why)
        return self.grasp.pickup(name)

    def put(self, receptacle: str) -> ActionResult:
        sim = self.sim_env
        if sim.held is None:
            return self.drive.finish(False, "the hand is empty")
        if receptacle not in sim.receptacle_names:
            return self.drive.finish(False, f"{receptacle} is not a receptacle (receptacles: {list(sim.receptacle_names)})")
        if receptacle in sim.objects.openable and not sim.is_open(receptacle):
            return self.drive.finish(False, f"the {receptacle} is closed")
        why = self._interactable(receptacle)
        if why:
            return self.drive.finish(False, why)
        obj = sim.held
        if receptacle in sim.furniture_names:  # the point of the top nearest to the robot
            top = self.perception.nearest_point(receptacle)
        else:  # the shelf of an openable receptacle
            top = sim.support_point(receptacle)
        place = np.asarray([top[0], top[1], top[2] + sim.object_half_height(obj) + 0.003])
        return self.grasp.put(obj, receptacle, place)

    def drop(self) -> ActionResult:
        sim = self.sim_env
        if sim.held is None:
            return self.drive.finish(False, "the hand is empty")
        sim.release_held()
        self.drive.grip = 0.05
        self.drive.apply_targets()
        for _ in range(10):
            self.drive.control_step()
        return self.drive.finish(True)

    def open_close(self, name: str, open_: bool, n_poses: int = 8) -> ActionResult:
        """The door swings along ``n_poses`` collision-checked angles, then a drive holds it
        (:meth:`~.drive.FetchDrive.swing_door`)."""
        sim = self.sim_env
        if name not in sim.objects.openable:
            return self.drive.finish(False, f"{name} cannot be opened or closed (openable: {sorted(sim.objects.openable)})")
        if sim.is_open(name) == open_:
            return self.drive.finish(False, f"the {name} is already {'open' if open_ else 'closed'}")
        why = self._interactable(name)
        if why:
            return self.drive.finish(False, why)
        snap = self.snapshot()
        if not self.drive.swing_door(sim.entity_names[name], DOOR_OPEN_ANGLE if open_ else 0.0, n_poses):
            self.restore(snap)
            return self.drive.finish(False, "the door would hit the robot")
        return self.drive.finish(True)

    def toggle(self, name: str, on: bool) -> ActionResult:
        sim = self.sim_env
        if name not in sim.objects.toggleable:
            return self.drive.finish(False, f"{name} cannot be toggled (toggleable: {sorted(sim.objects.toggleable)})")
        if sim.is_on(name) == on:
            return self.drive.finish(False, f"the light is already {'on' if on else 'off'}")
        why = self._interactable(name)
        if why:
            return self.drive.finish(False, why)
        sim.light_on = on
        return self.drive.finish(True)
