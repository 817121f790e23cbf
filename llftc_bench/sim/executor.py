"""Discrete actions in the spirit of AI2-THOR, executed by Fetch's drives in PhysX.

:class:`ActionExecutor` runs one verb of :mod:`.vocabulary` on a
:class:`~llftc_bench.sim.household.HouseholdScene` and reports an
:class:`ActionResult` (success and, on failure, why). A blocked or impossible action
leaves the world as it was (AI2-THOR's semantics): every action that moves something
snapshots the simulator first and restores it on failure.

The executor decides whether an action can happen (from the object catalog's
capabilities, visibility and reachability) and where it goes; it holds one navigation
backend (:mod:`.navigation`: ``physical`` or ``teleport``) and one grasp backend
(:mod:`.grasp`: ``magic`` or ``physical``) that carry the motion out. :meth:`ActionExecutor.using`
swaps them for the length of a ``with`` block (the planner searches with ``teleport``).

The robot's joints are driven through PhysX directly by the base class
:class:`~llftc_bench.sim.drive.FetchDrive`.
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from llftc_bench.sim.assets import DOOR_OPEN_ANGLE
from llftc_bench.sim.drive import ActionResult, FetchDrive
from llftc_bench.sim.fetch import ARM_TUCK, BODY_REST, HEAD_TILT_LIMITS
from llftc_bench.sim.grasp import GRASP_BACKENDS, GraspBackend
from llftc_bench.sim.household import HouseholdScene
from llftc_bench.sim.navigation import NAVIGATION_BACKENDS, NavigationBackend
from llftc_bench.sim.perception import Perception
from llftc_bench.sim.physx_state import PhysxState, State
from llftc_bench.sim.vocabulary import TAKES_OBJECT, Action

__all__ = ["ActionExecutor", "Snapshot"]

MOVES = {Action.MoveAhead: 0.0, Action.MoveBack: math.pi, Action.MoveLeft: math.pi / 2,
         Action.MoveRight: -math.pi / 2}


@dataclass
class Snapshot:
    """Everything needed to put the scene and the executor back exactly as they were."""

    sim: State  # the scene's dynamic state (PhysxState.capture: what ManiSkill's get_state_dict holds)
    light_on: bool
    held: str | None
    held_magic: bool
    nominal: tuple[float, float, float]
    arm_target: np.ndarray
    body_target: np.ndarray
    grip: float
    door_target: float


class ActionExecutor(FetchDrive):
    """Executes discrete actions on a scene.

    Args:
        sim_env: the unwrapped ManiSkill env of the scene (control mode ``discrete``).
        perception: its :class:`Perception` (visibility and reachability decide interactions).
        navigation: a name of :data:`NAVIGATION_BACKENDS` (``"physical"`` or ``"teleport"``).
        grasp: a name of :data:`GRASP_BACKENDS` (``"magic"`` or ``"physical"``).
        move_step: metres per MoveAhead/MoveBack/MoveLeft/MoveRight (AI2-THOR: 0.25).
        rotate_degrees: degrees per RotateLeft/RotateRight (AI2-THOR: 90).
        look_degrees: degrees per LookUp/LookDown (AI2-THOR: 30).

    ``navigation`` and ``grasp`` are the backends in use (objects with a ``name``).
    """

    def __init__(self, sim_env: HouseholdScene, perception: Perception, navigation: str = "physical",
                 grasp: str = "magic", move_step: float = 0.25, rotate_degrees: float = 90.0,
                 look_degrees: float = 30.0):
        if not (0 < move_step <= 1.0) or not (0 < rotate_degrees <= 180) or not (0 < look_degrees <= 90):
            raise ValueError(f"move_step={move_step} (0, 1] m, rotate_degrees={rotate_degrees} (0, 180], "
                             f"look_degrees={look_degrees} (0, 90]: a value is out of range")
        super().__init__(sim_env, perception.robot_entities)
        self.perception = perception
        self.physx_state = PhysxState(sim_env.scene)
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
            self._backends[key] = registry[name](self)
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
        self.arm_target = ARM_TUCK.copy()
        self.body_target = BODY_REST.copy()
        self.grip = 0.05
        self.door_target = 0.0
        self.nominal = self.base_pose()
        self.apply_targets()
        self.sync_queries()

    def snapshot(self) -> Snapshot:
        sim = self.sim_env
        return Snapshot(self.physx_state.capture(), sim.light_on, sim.held, sim.held_magic, self.nominal,
                        self.arm_target.copy(), self.body_target.copy(), self.grip, self.door_target)

    def restore(self, snap: Snapshot) -> None:
        """Put the scene and the executor back as ``snap`` has them (the action's step
        counts are kept)."""
        sim = self.sim_env
        if sim.held != snap.held or sim.held_magic != snap.held_magic:
            sim.release_held()
            if snap.held is not None:
                sim.hold(snap.held, magic=snap.held_magic)
        self.physx_state.apply(snap.sim)
        sim.light_on = snap.light_on
        self.nominal = snap.nominal
        self.arm_target, self.body_target = snap.arm_target.copy(), snap.body_target.copy()
        self.grip, self.door_target = snap.grip, snap.door_target
        self.apply_targets()
        sim.hold_door(self.door_target)
        self.sync_queries()

    # ------------------------------------------------------------------ dispatch
    def execute(self, verb: Action, obj: int = -1) -> ActionResult:
        """Run one action; ``obj`` indexes ``sim_env.object_names`` (ignored by verbs
        without an object)."""
        self.start_action()
        verb = Action(verb)
        name = None
        if verb in TAKES_OBJECT:
            names = self.sim_env.object_names
            if not 0 <= obj < len(names):
                return self.finish(False, f"{verb.name} needs an object index in [0, {len(names)}), got {obj}")
            name = names[obj]
        if verb is Action.Done:
            return self.finish(True)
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
        x0, y0, yaw0 = self.nominal
        tx = x0 + self.move_step * math.cos(yaw0 + direction)
        ty = y0 + self.move_step * math.sin(yaw0 + direction)
        return self.navigation.go(tx, ty, yaw0, max(1, math.ceil(self.move_step / 0.1)))

    def turn(self, angle: float) -> ActionResult:
        x0, y0, yaw0 = self.nominal
        return self.navigation.go(x0, y0, yaw0 + angle, max(1, math.ceil(abs(angle) / math.radians(15))))

    def tilt(self, delta: float) -> ActionResult:
        """LookUp (delta < 0) / LookDown (delta > 0) within the head's joint limits."""
        cur = self.body_target[1]
        new = min(max(cur + delta, HEAD_TILT_LIMITS[0]), HEAD_TILT_LIMITS[1])
        if abs(new - cur) < 1e-6:
            return self.finish(False, "head tilt at its limit")
        self.body_target[1] = new
        self.apply_targets()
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
            return self.finish(False, f"the hand already holds {sim.held}")
        if name not in sim.pickables:
            return self.finish(False, f"{name} cannot be picked up (pickable: {list(sim.pickables)})")
        why = self._interactable(name)
        if why:
            return self.finish(False, why)
        return self.grasp.pickup(name)

    def put(self, receptacle: str) -> ActionResult:
        sim = self.sim_env
        if sim.held is None:
            return self.finish(False, "the hand is empty")
        if receptacle not in sim.receptacle_names:
            return self.finish(False, f"{receptacle} is not a receptacle (receptacles: {list(sim.receptacle_names)})")
        if receptacle in sim.objects.openable and not sim.is_open(receptacle):
            return self.finish(False, f"the {receptacle} is closed")
        why = self._interactable(receptacle)
        if why:
            return self.finish(False, why)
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
            return self.finish(False, "the hand is empty")
        sim.release_held()
        self.grip = 0.05
        self.apply_targets()
        for _ in range(10):
            self.control_step()
        return self.finish(True)

    def open_close(self, name: str, open_: bool, n_poses: int = 8) -> ActionResult:
        """The door swings along ``n_poses`` collision-checked angles (one PhysX substep
        each, like the teleport backend), then a drive holds it. A door driven by its
        motor instead fell asleep or stalled half open after snapshot restores."""
        sim = self.sim_env
        if name not in sim.objects.openable:
            return self.finish(False, f"{name} cannot be opened or closed (openable: {sorted(sim.objects.openable)})")
        if sim.is_open(name) == open_:
            return self.finish(False, f"the {name} is already {'open' if open_ else 'closed'}")
        why = self._interactable(name)
        if why:
            return self.finish(False, why)
        snap = self.snapshot()
        start, target = sim.door_angle, (DOOR_OPEN_ANGLE if open_ else 0.0)
        entities = sim.entity_names[name]
        for i in range(1, n_poses + 1):
            q = start + (target - start) * i / n_poses
            sim.set_door_angle(q)
            sim.hold_door(q)
            self.substep()
            if self.contacts() & entities:
                self.restore(snap)
                return self.finish(False, "the door would hit the robot")
        self.door_target = target
        self.sync_queries()
        return self.finish(True)

    def toggle(self, name: str, on: bool) -> ActionResult:
        sim = self.sim_env
        if name not in sim.objects.toggleable:
            return self.finish(False, f"{name} cannot be toggled (toggleable: {sorted(sim.objects.toggleable)})")
        if sim.is_on(name) == on:
            return self.finish(False, f"the light is already {'on' if on else 'off'}")
        why = self._interactable(name)
        if why:
            return self.finish(False, why)
        sim.light_on = on
        return self.finish(True)
