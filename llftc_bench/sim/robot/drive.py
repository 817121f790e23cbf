"""Fetch's drives in PhysX: the low level the executor and its backends move the robot with.

:class:`FetchDrive` sets the robot's joint drive targets directly on the PhysX
articulation and steps PhysX itself (``px.step``), instead of ManiSkill's per-step
controller path: the same drives as the ``discrete`` control mode of
:class:`~llftc_bench.sim.robot.fetch.LLfTCFetch`, with less Python per substep. It counts the
control steps and PhysX substeps of the action under way (:meth:`FetchDrive.finish`),
holds the targets (arm, body, gripper, the nominal base pose the base loop tracks) and
reports contacts between the robot and the world.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from llftc_bench.sim.robot.fetch import ARM_TUCK, BODY_REST
from llftc_bench.sim.scene.household import HouseholdScene

LINEAR_GAIN, YAW_GAIN = 3.0, 5.0  # 1/s, proportional gains of the base pose loop
MAX_SPEED, MAX_YAW_RATE = 0.6, 3.14  # m/s, rad/s


def wrap(a: float) -> float:
    """An angle (rad) wrapped into [-pi, pi). Here, at the bottom of the robot's modules, since
    the drive's base loop, the navigation backends and the grasp backends all use it."""
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class ActionResult:
    """Outcome of one discrete action."""

    success: bool
    reason: str = ""  # empty on success; why it failed otherwise
    control_steps: int = 0
    physx_steps: int = 0


class FetchDrive:
    """The joints, drives and contacts of Fetch in ``sim_env`` (``robot_entities``: the
    PhysX entity names of the robot's links).

    ``arm_target``, ``body_target``, ``grip`` and ``nominal`` are the targets the drives
    hold, ``door_target`` the angle the fridge door's drive holds (where the last
    Open/Close left it); the executor sets them (``reset``) before the first
    :meth:`control_step`.
    """

    arm_target: np.ndarray
    body_target: np.ndarray
    grip: float
    nominal: tuple[float, float, float]
    door_target: float

    def __init__(self, sim_env: HouseholdScene, robot_entities: set[str]):
        self.sim_env = sim_env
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
        self.robot_entities = robot_entities
        self.ground_entity = sim_env.ground._objs[0].name
        self._steps, self._extra_px = 0, 0

    def reset_targets(self) -> None:
        """The targets of an episode's start: arm tucked, body at rest, gripper open, door
        closed, the nominal pose where the base is."""
        self.arm_target = ARM_TUCK.copy()
        self.body_target = BODY_REST.copy()
        self.grip = 0.05
        self.door_target = 0.0
        self.nominal = self.base_pose()
        self.apply_targets()
        self.sync_queries()

    def start_action(self) -> None:
        """Zero the step counts: an action begins."""
        self._steps, self._extra_px = 0, 0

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

    def apply_targets(self) -> None:
        """Set the arm, body and gripper drives to :attr:`arm_target`, :attr:`body_target` and :attr:`grip`."""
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

    def swing_door(self, door: set[str], target: float, n_poses: int) -> bool:
        """Swing the door (PhysX entities ``door``) to ``target`` along ``n_poses``
        collision-checked angles, one substep each (like the teleport backend), its drive
        holding each; False at the first angle where it touches the robot (the caller
        restores). A door driven by its motor instead fell asleep or stalled half open
        after snapshot restores."""
        sim = self.sim_env
        start = sim.door_angle
        for i in range(1, n_poses + 1):
            q = start + (target - start) * i / n_poses
            sim.set_door_angle(q)
            sim.hold_door(q)
            self.substep()
            if self.contacts() & door:
                return False
        self.door_target = target
        self.sync_queries()
        return True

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
