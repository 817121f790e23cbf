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

The executor drives the robot's joints through PhysX directly (targets set on the
articulation's joints, then ``px.step``) instead of ManiSkill's per-step controller
path: the same drives as the ``discrete`` control mode of
:class:`~llftc_bench.sim.fetch.LLfTCFetch`, with less Python per substep.
"""
from __future__ import annotations

import math
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from llftc_bench.sim.assets import FRIDGE_OPEN_ANGLE
from llftc_bench.sim.fetch import ARM_TUCK, BODY_REST, HEAD_TILT_LIMITS
from llftc_bench.sim.grasp import GRASP_BACKENDS, GRASP_MODES, GraspBackend
from llftc_bench.sim.household import HouseholdScene
from llftc_bench.sim.navigation import NAV_BACKENDS, NAVIGATION_BACKENDS, NavigationBackend, wrap
from llftc_bench.sim.perception import Perception
from llftc_bench.sim.vocabulary import TAKES_OBJECT, Action

__all__ = ["GRASP_MODES", "NAV_BACKENDS", "ActionExecutor", "ActionResult", "Snapshot"]

LINEAR_GAIN, YAW_GAIN = 3.0, 5.0  # 1/s, proportional gains of the base pose loop
MAX_SPEED, MAX_YAW_RATE = 0.6, 3.14  # m/s, rad/s
MOVES = {Action.MoveAhead: 0.0, Action.MoveBack: math.pi, Action.MoveLeft: math.pi / 2,
         Action.MoveRight: -math.pi / 2}


@dataclass(frozen=True)
class ActionResult:
    """Outcome of one discrete action."""

    success: bool
    reason: str = ""  # empty on success; why it failed otherwise
    control_steps: int = 0
    physx_steps: int = 0


@dataclass
class Snapshot:
    """Everything needed to put the scene and the executor back exactly as they were."""

    sim: dict
    light_on: bool
    held: str | None
    held_magic: bool
    nominal: tuple[float, float, float]
    arm_target: np.ndarray
    body_target: np.ndarray
    grip: float
    door_target: float


class ActionExecutor:
    """Executes discrete actions on a scene.

    Args:
        sim_env: the unwrapped ManiSkill env of the scene (control mode ``discrete``).
        perception: its :class:`Perception` (visibility and reachability decide interactions).
        navigation: a name of :data:`NAV_BACKENDS` (``"physical"`` or ``"teleport"``).
        grasp: a name of :data:`GRASP_MODES` (``"magic"`` or ``"physical"``).
        move_step: metres per MoveAhead/MoveBack/MoveLeft/MoveRight (AI2-THOR: 0.25).
        rotate_degrees: degrees per RotateLeft/RotateRight (AI2-THOR: 90).
        look_degrees: degrees per LookUp/LookDown (AI2-THOR: 30).

    ``navigation`` and ``grasp`` are the backends in use (objects with a ``name``).
    """

    def __init__(self, sim_env: HouseholdScene, perception: Perception, navigation: str = "physical",
                 grasp: str = "magic", move_step: float = 0.25, rotate_degrees: float = 90.0,
                 look_degrees: float = 30.0):
        if navigation not in NAV_BACKENDS:
            raise ValueError(f"navigation={navigation!r}: expected one of {list(NAV_BACKENDS)}")
        if grasp not in GRASP_MODES:
            raise ValueError(f"grasp={grasp!r}: expected one of {list(GRASP_MODES)}")
        if not (0 < move_step <= 1.0) or not (0 < rotate_degrees <= 180) or not (0 < look_degrees <= 90):
            raise ValueError(f"move_step={move_step} (0, 1] m, rotate_degrees={rotate_degrees} (0, 180], "
                             f"look_degrees={look_degrees} (0, 90]: a value is out of range")
        self.sim_env, self.perception = sim_env, perception
        self.move_step, self.rotate = move_step, math.radians(rotate_degrees)
        self.look = math.radians(look_degrees)
        robot = sim_env.agent.robot
        self.art = robot._objs[0]  # the PhysX articulation
        self.joints = self.art.get_active_joints()
        names = [j.name for j in robot.active_joints]  # same order as the PhysX joints
        self.base_idx = [names.index(n) for n in sim_env.agent.base_joint_names]
        self.arm_idx = [names.index(n) for n in sim_env.agent.arm_joint_names]
        self.body_idx = [names.index(n) for n in sim_env.agent.body_joint_names]
        self.grip_idx = [names.index(n) for n in sim_env.agent.gripper_joint_names]
        self.px = sim_env.scene.px
        self.substeps = sim_env._sim_steps_per_control
        self.robot_entities = perception.robot_entities
        self.ground_entity = sim_env.ground._objs[0].name
        self._backends: dict[str, NavigationBackend | GraspBackend] = {}
        self.navigation: NavigationBackend = self._backend("navigation", navigation)
        self.grasp: GraspBackend = self._backend("grasp", grasp)
        self._steps, self._extra_px = 0, 0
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

    def sync_queries(self) -> None:
        """Bring PhysX's scene-query structure (ray casts) up to date after poses were set
        (reset, restore, teleport): PhysX refreshes it only when it simulates, so this
        simulates one near-zero time step (1 us; nothing moves measurably)."""
        dt = self.px.timestep
        self.px.timestep = 1e-6
        self.px.step()
        self.px.timestep = dt

    def base_pose(self) -> tuple[float, float, float]:
        """The base's actual (x, y, yaw); ``nominal`` is the grid pose the last move reached."""
        q = self.art.get_qpos()
        return float(q[0]), float(q[1]), float(q[2])

    def snapshot(self) -> Snapshot:
        sim = self.sim_env
        return Snapshot(sim.get_state_dict(), sim.light_on, sim.held, sim.held_magic, self.nominal,
                        self.arm_target.copy(), self.body_target.copy(), self.grip, self.door_target)

    def restore(self, snap: Snapshot) -> None:
        """Put the scene and the executor back as ``snap`` has them (the action's step
        counts are kept)."""
        sim = self.sim_env
        if sim.held != snap.held or sim.held_magic != snap.held_magic:
            sim.release_held()
            if snap.held is not None:
                sim.hold(snap.held, magic=snap.held_magic)
        sim.set_state_dict(snap.sim)
        sim.light_on = snap.light_on
        self.nominal = snap.nominal
        self.arm_target, self.body_target = snap.arm_target.copy(), snap.body_target.copy()
        self.grip, self.door_target = snap.grip, snap.door_target
        self.apply_targets()
        sim.hold_door(self.door_target)
        self.sync_queries()

    # ------------------------------------------------------------------ drives (used by the backends)
    def apply_targets(self) -> None:
        """Set the arm, body and gripper drive targets to the executor's targets."""
        for i, q in zip(self.arm_idx, self.arm_target, strict=True):
            self.joints[i].set_drive_target(float(q))
        for i, q in zip(self.body_idx, self.body_target, strict=True):
            self.joints[i].set_drive_target(float(q))
        for i in self.grip_idx:
            self.joints[i].set_drive_target(float(self.grip))

    def set_base_velocity(self, fwd: float, lat: float, wz: float) -> None:
        """Ego-frame base velocity targets (m/s forward, m/s left, rad/s)."""
        yaw = float(self.art.get_qpos()[2])
        c, s = math.cos(yaw), math.sin(yaw)
        v = (c * fwd - s * lat, s * fwd + c * lat, wz)
        for i, vi in zip(self.base_idx, v, strict=True):
            self.joints[i].set_drive_velocity_target(vi)

    def track(self, x_t: float, y_t: float, yaw_t: float) -> tuple[float, float, float]:
        """Ego-frame velocity command of a proportional loop towards a base pose. The gains
        and the 0.6 m/s cap were tuned for a short move with little overshoot (about 6 mm
        over a 0.25 m step; benchmarks/actions.py measures the resulting times)."""
        x, y, yaw = self.base_pose()
        c, s = math.cos(yaw), math.sin(yaw)
        ex, ey = x_t - x, y_t - y
        fwd, lat = c * ex + s * ey, -s * ex + c * ey
        clip = lambda v, m: max(-m, min(m, v))  # noqa: E731
        return (clip(LINEAR_GAIN * fwd, MAX_SPEED), clip(LINEAR_GAIN * lat, MAX_SPEED),
                clip(YAW_GAIN * wrap(yaw_t - yaw), MAX_YAW_RATE))

    def control_step(self, base: tuple[float, float, float] | None = None) -> None:
        """One control step: base velocity (default: hold the nominal pose, so arm reaction
        forces cannot push the base), then the PhysX substeps."""
        self.set_base_velocity(*(base if base is not None else self.track(*self.nominal)))
        for _ in range(self.substeps):
            self.px.step()
        self.sim_env.carry_held()
        self._steps += 1

    def substep(self) -> None:
        """One PhysX substep outside a control step (to generate contacts of a set pose)."""
        self.px.step()
        self._extra_px += 1

    def contacts(self) -> set[str]:
        """Names of things (not the floor, not a held object) touching the robot."""
        sim = self.sim_env
        held = sim.entity_names[sim.held] if sim.held else set()
        hits = set()
        for c in self.px.get_contacts():
            n0, n1 = c.bodies[0].entity.name, c.bodies[1].entity.name
            r0, r1 = n0 in self.robot_entities, n1 in self.robot_entities
            if r0 == r1:
                continue
            other = n1 if r0 else n0
            if other == self.ground_entity or other in held:
                continue
            if any(p.separation < -1e-3 or (abs(p.impulse[0]) + abs(p.impulse[1]) + abs(p.impulse[2])) > 1e-3
                   for p in c.points):
                hits.add(other)
        return hits

    def teleport_base(self, x: float, y: float, yaw: float) -> None:
        """Set the base joints to (x, y, yaw) at rest, carrying a held object along."""
        sim = self.sim_env
        rel = None
        if sim.held is not None and not sim.held_magic:  # carry a friction-held object rigidly
            rel = sim.agent.tcp.pose.sp.inv() * sim.pickables[sim.held].pose.sp
        q = self.art.get_qpos()
        q[self.base_idx] = (x, y, yaw)
        self.art.set_qpos(q)
        qv = self.art.get_qvel()
        qv[self.base_idx] = 0.0
        self.art.set_qvel(qv)
        for i in self.base_idx:
            self.joints[i].set_drive_velocity_target(0.0)
        if rel is not None:
            sim.place_held(sim.agent.tcp.pose.sp * rel)
        sim.carry_held()

    def finish(self, ok: bool, reason: str = "") -> ActionResult:
        """The result of the action under way, with its step counts."""
        n = self._steps
        return ActionResult(ok, "" if ok else reason, n, n * self.substeps + self._extra_px)

    def blocked(self, hits: set[str]) -> str:
        """The failure reason of a move stopped by contacts with the entities ``hits``."""
        return "blocked by " + ", ".join(sorted(self._object_of(h) for h in hits))

    def _object_of(self, entity: str) -> str:
        for name, ents in self.sim_env.entity_names.items():
            if entity in ents:
                return name
        return re.sub(r"^scene-\d+[-_]", "", entity)  # walls: ManiSkill prefixes the sub-scene

    # ------------------------------------------------------------------ dispatch
    def execute(self, verb: Action, obj: int = -1) -> ActionResult:
        """Run one action; ``obj`` indexes ``sim_env.object_names`` (ignored by verbs
        without an object)."""
        self._steps, self._extra_px = 0, 0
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
        start, target = sim.fridge_angle, (FRIDGE_OPEN_ANGLE if open_ else 0.0)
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
