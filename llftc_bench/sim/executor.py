"""Discrete actions in the spirit of AI2-THOR, executed by Fetch's drives in PhysX.

:class:`ActionExecutor` runs one verb of :mod:`.vocabulary` on a
:class:`~llftc_bench.sim.household.HouseholdScene` and reports an
:class:`ActionResult` (success and, on failure, why). A blocked or impossible action
leaves the world as it was (AI2-THOR's semantics): every action that moves something
snapshots the simulator first and restores it on failure.

Navigation backends:

- ``physical``: closed-loop driving. Each control step (20 Hz, 5 PhysX substeps of
  10 ms) a proportional loop on the base pose sets the holonomic base's velocity
  targets; a contact between the robot and anything but the floor aborts the move.
  The loop tracks a nominal grid pose, so drift does not accumulate over moves.
- ``teleport``: the base joints are set along the path (every <= 10 cm or 15 degrees)
  and one PhysX substep per pose reports contacts (collision-checked poses, no dynamics).

Grasp modes:

- ``magic``: like AI2-THOR's PickupObject, a visible, reachable object is attached to
  the gripper (kinematic, ignoring the robot's collisions); the arm stays tucked.
- ``physical``: inverse kinematics (Pinocchio, joint limits checked, several seeds) moves
  the arm to a top-down (or, for an object on the fridge shelf, side) grasp, the fingers
  close and friction holds the object. Reliable for objects on tables and counters.

The executor drives the robot's joints through PhysX directly (targets set on the
articulation's joints, then ``px.step``) instead of ManiSkill's per-step controller
path: the same drives as the ``discrete`` control mode of
:class:`~llftc_bench.sim.fetch.LLfTCFetch`, with less Python per substep.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import sapien
import torch

from llftc_bench.sim.fetch import ARM_CARRY, ARM_LIMITS, ARM_TUCK, ARM_WAYPOINTS, BODY_REST, HEAD_TILT_LIMITS
from llftc_bench.sim.household import FRIDGE_OPEN_ANGLE, HouseholdScene
from llftc_bench.sim.perception import TILT_QIDX, Perception
from llftc_bench.sim.vocabulary import Action

NAV_BACKENDS = ("physical", "teleport")
GRASP_MODES = ("magic", "physical")
QY90 = sapien.Pose(q=[0.7071068, 0, 0.7071068, 0])  # gripper x-axis -> world -z (top-down)
CONTINUOUS_ARM_JOINTS = (2, 4, 6)
LINEAR_GAIN, YAW_GAIN = 3.0, 5.0  # 1/s, proportional gains of the base pose loop
MAX_SPEED, MAX_YAW_RATE = 0.6, 3.14  # m/s, rad/s
#: the teleport backend also checks a pose this far past the target, covering the
#: physical backend's overshoot, so that a plan found with one backend replays on the other
TELEPORT_MARGIN = 0.02


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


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
        scene: the unwrapped ManiSkill scene (control mode ``discrete``).
        perception: its :class:`Perception` (visibility and reachability decide interactions).
        navigation: ``"physical"`` or ``"teleport"``.
        grasp: ``"magic"`` or ``"physical"``.
        move_step: metres per MoveAhead/MoveBack/MoveLeft/MoveRight (AI2-THOR: 0.25).
        rotate_degrees: degrees per RotateLeft/RotateRight (AI2-THOR: 90).
        look_degrees: degrees per LookUp/LookDown (AI2-THOR: 30).
    """

    def __init__(self, scene: HouseholdScene, perception: Perception, navigation: str = "physical",
                 grasp: str = "magic", move_step: float = 0.25, rotate_degrees: float = 90.0,
                 look_degrees: float = 30.0):
        if navigation not in NAV_BACKENDS:
            raise ValueError(f"navigation={navigation!r}: expected one of {list(NAV_BACKENDS)}")
        if grasp not in GRASP_MODES:
            raise ValueError(f"grasp={grasp!r}: expected one of {list(GRASP_MODES)}")
        if not (0 < move_step <= 1.0) or not (0 < rotate_degrees <= 180) or not (0 < look_degrees <= 90):
            raise ValueError(f"move_step={move_step} (0, 1] m, rotate_degrees={rotate_degrees} (0, 180], "
                             f"look_degrees={look_degrees} (0, 90]: a value is out of range")
        self.scene, self.perception = scene, perception
        self.navigation, self.grasp = navigation, grasp
        self.move_step, self.rotate = move_step, math.radians(rotate_degrees)
        self.look = math.radians(look_degrees)
        robot = scene.agent.robot
        self.art = robot._objs[0]  # the PhysX articulation
        self.joints = self.art.get_active_joints()
        names = [j.name for j in robot.active_joints]  # same order as the PhysX joints
        self.base_idx = [names.index(n) for n in scene.agent.base_joint_names]
        self.arm_idx = [names.index(n) for n in scene.agent.arm_joint_names]
        self.body_idx = [names.index(n) for n in scene.agent.body_joint_names]
        self.grip_idx = [names.index(n) for n in scene.agent.gripper_joint_names]
        self.px = scene.scene.px
        self.substeps = scene._sim_steps_per_control
        self.robot_entities = perception.robot_entities
        self.ground_entity = scene.ground._objs[0].name
        self._pinocchio = None
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Call after the scene's reset: the nominal pose is the start pose."""
        self.arm_target = ARM_TUCK.copy()
        self.body_target = BODY_REST.copy()
        self.grip = 0.05
        self.door_target = 0.0
        self.nominal = self.base_pose()
        self._apply_targets()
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
        q = self.art.get_qpos()
        return float(q[0]), float(q[1]), float(q[2])

    def snapshot(self) -> Snapshot:
        sc = self.scene
        return Snapshot(sc.get_state_dict(), sc.light_on, sc.held, sc.held_magic, self.nominal,
                        self.arm_target.copy(), self.body_target.copy(), self.grip, self.door_target)

    def restore(self, snap: Snapshot) -> None:
        sc = self.scene
        if sc.held != snap.held or sc.held_magic != snap.held_magic:
            sc.release_held()
            if snap.held is not None:
                sc.hold(snap.held, magic=snap.held_magic)
        sc.set_state_dict(snap.sim)
        sc.light_on = snap.light_on
        self.nominal = snap.nominal
        self.arm_target, self.body_target = snap.arm_target.copy(), snap.body_target.copy()
        self.grip, self.door_target = snap.grip, snap.door_target
        self._apply_targets()
        self._set_door_drive(self.door_target)
        self.sync_queries()

    # ------------------------------------------------------------------ low level
    def _apply_targets(self) -> None:
        for i, q in zip(self.arm_idx, self.arm_target, strict=True):
            self.joints[i].set_drive_target(float(q))
        for i, q in zip(self.body_idx, self.body_target, strict=True):
            self.joints[i].set_drive_target(float(q))
        for i in self.grip_idx:
            self.joints[i].set_drive_target(float(self.grip))

    def _set_base_velocity(self, fwd: float, lat: float, wz: float) -> None:
        yaw = float(self.art.get_qpos()[2])
        c, s = math.cos(yaw), math.sin(yaw)
        v = (c * fwd - s * lat, s * fwd + c * lat, wz)
        for i, vi in zip(self.base_idx, v, strict=True):
            self.joints[i].set_drive_velocity_target(vi)

    def _track(self, x_t: float, y_t: float, yaw_t: float) -> tuple[float, float, float]:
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

    def _control_step(self, base: tuple[float, float, float] | None = None) -> None:
        """One control step: base velocity (default: hold the nominal pose, so arm reaction
        forces cannot push the base), then the PhysX substeps."""
        self._set_base_velocity(*(base if base is not None else self._track(*self.nominal)))
        for _ in range(self.substeps):
            self.px.step()
        self.scene.carry_held()
        self._steps += 1

    def _contacts(self) -> set[str]:
        """Names of things (not the floor, not a held object) touching the robot."""
        held = self.scene.entity_names[self.scene.held] if self.scene.held else set()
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

    def _teleport_base(self, x: float, y: float, yaw: float) -> None:
        sc = self.scene
        rel = None
        if sc.held is not None and not sc.held_magic:  # carry a friction-held object rigidly
            rel = sc.agent.tcp.pose.sp.inv() * sc.pickables[sc.held].pose.sp
        q = self.art.get_qpos()
        q[self.base_idx] = (x, y, yaw)
        self.art.set_qpos(q)
        qv = self.art.get_qvel()
        qv[self.base_idx] = 0.0
        self.art.set_qvel(qv)
        for i in self.base_idx:
            self.joints[i].set_drive_velocity_target(0.0)
        if rel is not None:
            held = sc.pickables[sc.held]
            held.set_pose(sc.agent.tcp.pose.sp * rel)
            held.set_linear_velocity(torch.zeros(1, 3))
            held.set_angular_velocity(torch.zeros(1, 3))
        sc.carry_held()

    def _finish(self, ok: bool, reason: str = "") -> ActionResult:
        n = self._steps
        return ActionResult(ok, "" if ok else reason, n, n * self.substeps + self._extra_px)

    def _blocked(self, hits: set[str]) -> str:
        return "blocked by " + ", ".join(sorted(self._object_of(h) for h in hits))

    def _object_of(self, entity: str) -> str:
        for name, ents in self.scene.entity_names.items():
            if entity in ents:
                return name
        return re.sub(r"^scene-\d+[-_]", "", entity)  # walls: ManiSkill prefixes the sub-scene

    # ------------------------------------------------------------------ dispatch
    def execute(self, verb: Action, obj: int = -1) -> ActionResult:
        """Run one action; ``obj`` indexes ``scene.object_names`` (ignored by verbs
        without an object)."""
        self._steps, self._extra_px = 0, 0
        verb = Action(verb)
        name = None
        if verb in (Action.PickupObject, Action.PutObject, Action.OpenObject, Action.CloseObject,
                    Action.ToggleObjectOn, Action.ToggleObjectOff):
            names = self.scene.object_names
            if not 0 <= obj < len(names):
                return self._finish(False, f"{verb.name} needs an object index in [0, {len(names)}), got {obj}")
            name = names[obj]
        if verb is Action.Done:
            return self._finish(True)
        if verb in (Action.MoveAhead, Action.MoveBack, Action.MoveLeft, Action.MoveRight):
            ang = {Action.MoveAhead: 0.0, Action.MoveBack: math.pi,
                   Action.MoveLeft: math.pi / 2, Action.MoveRight: -math.pi / 2}[verb]
            return self.move(ang)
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
        return self._go(tx, ty, yaw0, max(1, math.ceil(self.move_step / 0.1)))

    def turn(self, angle: float) -> ActionResult:
        x0, y0, yaw0 = self.nominal
        return self._go(x0, y0, yaw0 + angle, max(1, math.ceil(abs(angle) / math.radians(15))))

    def _go(self, tx: float, ty: float, tyaw: float, n_checks: int, max_steps: int = 60) -> ActionResult:
        snap = self.snapshot()
        x0, y0, yaw0 = self.nominal
        if self.navigation == "teleport":
            d = math.hypot(tx - x0, ty - y0)
            over = 1.0 + (TELEPORT_MARGIN / d if d > 0 else 0.0)
            for i in range(1, n_checks + 2):
                f = i / n_checks if i <= n_checks else over
                self._teleport_base(x0 + (tx - x0) * f, y0 + (ty - y0) * f, yaw0 + wrap(tyaw - yaw0) * f)
                self.px.step()  # one substep to generate contacts
                self._extra_px += 1
                hits = self._contacts()
                if hits:
                    self.restore(snap)
                    return self._finish(False, self._blocked(hits))
            self._teleport_base(tx, ty, tyaw)  # undo the substeps' drift
            self.sync_queries()
            self.nominal = (tx, ty, tyaw)
            return self._finish(True)
        for _ in range(max_steps):
            x, y, yaw = self.base_pose()
            qv = self.art.get_qvel()
            if (math.hypot(tx - x, ty - y) < 0.005 and abs(wrap(tyaw - yaw)) < 0.01
                    and math.hypot(qv[0], qv[1]) < 0.02 and abs(qv[2]) < 0.05):
                self.nominal = (tx, ty, tyaw)
                return self._finish(True)
            self._control_step(self._track(tx, ty, tyaw))
            hits = self._contacts()
            if hits:
                steps = self._steps
                self.restore(snap)
                self._steps = steps
                return self._finish(False, self._blocked(hits))
        x, y, yaw = self.base_pose()
        if math.hypot(tx - x, ty - y) < 0.02 and abs(wrap(tyaw - yaw)) < 0.03:
            self.nominal = (tx, ty, tyaw)
            return self._finish(True)
        steps = self._steps
        self.restore(snap)
        self._steps = steps
        return self._finish(False, f"did not reach the target pose (off by {math.hypot(tx - x, ty - y):.3f} m)")

    def tilt(self, delta: float) -> ActionResult:
        """LookUp (delta < 0) / LookDown (delta > 0) within the head's joint limits."""
        cur = self.body_target[1]
        new = min(max(cur + delta, HEAD_TILT_LIMITS[0]), HEAD_TILT_LIMITS[1])
        if abs(new - cur) < 1e-6:
            return self._finish(False, "head tilt at its limit")
        self.body_target[1] = new
        self._apply_targets()
        if self.navigation == "teleport":
            q = self.art.get_qpos()
            q[TILT_QIDX] = new
            self.art.set_qpos(q)
            self.sync_queries()
            return self._finish(True)
        for _ in range(30):
            self._control_step()
            if abs(float(self.art.get_qpos()[TILT_QIDX]) - new) < 0.02:
                break
        return self._finish(True)

    # ------------------------------------------------------------------ interaction checks
    def _interactable(self, name: str) -> str:
        """'' if ``name`` is visible and reachable, else why not."""
        if not self.perception.visible(name):
            return f"{name} is not visible"
        if not self.perception.reachable(name, True):
            return f"{name} is not reachable"
        return ""

    # ------------------------------------------------------------------ pick, put, drop
    def pickup(self, name: str) -> ActionResult:
        sc = self.scene
        if sc.held is not None:
            return self._finish(False, f"the hand already holds {sc.held}")
        if name not in sc.pickables:
            return self._finish(False, f"{name} cannot be picked up (pickable: {list(sc.pickables)})")
        why = self._interactable(name)
        if why:
            return self._finish(False, why)
        if self.grasp == "magic":
            sc.hold(name, magic=True)
            self._control_step()
            return self._finish(True)
        return self._physical_pickup(name)

    def put(self, receptacle: str) -> ActionResult:
        sc = self.scene
        if sc.held is None:
            return self._finish(False, "the hand is empty")
        if receptacle not in sc.receptacle_names:
            return self._finish(False, f"{receptacle} is not a receptacle (receptacles: {list(sc.receptacle_names)})")
        if receptacle == "fridge" and sc.fridge_angle < 1.0:
            return self._finish(False, "the fridge is closed")
        why = self._interactable(receptacle)
        if why:
            return self._finish(False, why)
        obj = sc.held
        if receptacle == "fridge":
            top = sc.support_point("fridge")
        else:
            top = self.perception.nearest_point(receptacle)
        place = [top[0], top[1], top[2] + sc.object_half_height(obj) + 0.003]
        if self.grasp == "magic":
            sc.release_held()
            sc.pickables[obj].set_pose(sapien.Pose(place, sc.upright(obj)))
            for _ in range(3):
                self._control_step()
            ok = sc.on_receptacle(obj, receptacle)
            return self._finish(ok, "" if ok else f"{obj} did not come to rest on {receptacle}")
        return self._physical_put(obj, receptacle, np.asarray(place))

    def drop(self) -> ActionResult:
        sc = self.scene
        if sc.held is None:
            return self._finish(False, "the hand is empty")
        sc.release_held()
        self.grip = 0.05
        self._apply_targets()
        for _ in range(10):
            self._control_step()
        return self._finish(True)

    # ------------------------------------------------------------------ fridge and switch
    def _set_door_drive(self, target: float) -> None:
        """A stiff position drive holds the door where the last Open/Close left it."""
        door = self.scene.fridge_door
        door.set_drive_properties(stiffness=200.0, damping=40.0, force_limit=200.0)
        door.set_drive_target(torch.tensor([[target]]))

    def open_close(self, name: str, open_: bool, n_poses: int = 8) -> ActionResult:
        """The door swings along ``n_poses`` collision-checked angles (one PhysX substep
        each, like the teleport backend), then a drive holds it. A door driven by its
        motor instead fell asleep or stalled half open after snapshot restores."""
        sc = self.scene
        if name != "fridge":
            return self._finish(False, f"{name} cannot be opened or closed (openable: ['fridge'])")
        if (sc.fridge_angle > 1.0) == open_:
            return self._finish(False, f"the fridge is already {'open' if open_ else 'closed'}")
        why = self._interactable(name)
        if why:
            return self._finish(False, why)
        snap = self.snapshot()
        start, target = sc.fridge_angle, (FRIDGE_OPEN_ANGLE if open_ else 0.0)
        fridge = sc.entity_names["fridge"]
        for i in range(1, n_poses + 1):
            q = start + (target - start) * i / n_poses
            sc.fridge.set_qpos(torch.tensor([[q]]))
            sc.fridge.set_qvel(torch.zeros(1, 1))
            self._set_door_drive(q)
            self.px.step()
            self._extra_px += 1
            if self._contacts() & fridge:
                self.restore(snap)
                return self._finish(False, "the door would hit the robot")
        self.door_target = target
        self.sync_queries()
        return self._finish(True)

    def toggle(self, name: str, on: bool) -> ActionResult:
        sc = self.scene
        if name != "light_switch":
            return self._finish(False, f"{name} cannot be toggled (toggleable: ['light_switch'])")
        if sc.light_on == on:
            return self._finish(False, f"the light is already {'on' if on else 'off'}")
        why = self._interactable(name)
        if why:
            return self._finish(False, why)
        sc.light_on = on
        return self._finish(True)

    # ------------------------------------------------------------------ physical grasp
    @property
    def pinocchio(self):
        if self._pinocchio is None:
            self._pinocchio = self.scene.agent.robot.create_pinocchio_model()
            names = [lk.name for lk in self.scene.agent.robot.links]
            self._gripper_link = names.index("gripper_link")
        return self._pinocchio

    def ik(self, p: np.ndarray, yaw: float, dz: float = 0.0, seed: np.ndarray | None = None,
           side: bool = False, back: float = 0.0) -> np.ndarray | None:
        """Arm joints putting the gripper at ``p`` (+dz): top-down, or from the side along
        ``yaw`` backed off by ``back``. Pinocchio's CLIK ignores joint limits and wraps
        continuous joints, so results are checked against the limits over several seeds."""
        pm = self.pinocchio
        qfull = self.art.get_qpos().astype(np.float64)
        qz = [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)]
        if side:
            goal = sapien.Pose([p[0] - back * math.cos(yaw), p[1] - back * math.sin(yaw), p[2] + dz], qz)
        else:
            goal = sapien.Pose([p[0], p[1], p[2] + dz], qz) * QY90
        mask = np.zeros(len(qfull), dtype=np.int32)
        mask[self.arm_idx] = 1
        seeds = ([seed] if seed is not None else []) + [ARM_CARRY, qfull[self.arm_idx]]
        for sd in seeds:
            q0 = qfull.copy()
            q0[self.arm_idx] = sd
            q, ok, _ = pm.compute_inverse_kinematics(self._gripper_link, goal, initial_qpos=q0,
                                                     active_qmask=mask, max_iterations=300)
            qa = np.asarray(q)[self.arm_idx].copy()
            for i in CONTINUOUS_ARM_JOINTS:
                qa[i] = sd[i] + wrap(qa[i] - sd[i])
            if ok and np.all(qa >= ARM_LIMITS[:, 0]) and np.all(qa <= ARM_LIMITS[:, 1]):
                return qa
        return None

    def _arm_to(self, q_arm: np.ndarray, max_dq: float = 0.08, tol: float = 0.02) -> None:
        start = self.art.get_qpos()[self.arm_idx]
        n = max(1, math.ceil(float(np.max(np.abs(q_arm - start))) / max_dq))
        for i in range(1, n + 1):
            self.arm_target = start + (q_arm - start) * i / n
            self._apply_targets()
            self._control_step()
        for _ in range(40):
            if np.max(np.abs(self.art.get_qpos()[self.arm_idx] - q_arm)) < tol:
                break
            self._control_step()

    def _via_waypoints(self, to_carry: bool) -> None:
        tucked = np.max(np.abs(self.art.get_qpos()[self.arm_idx] - ARM_TUCK)) < 0.1
        if to_carry and tucked:
            for wp in ARM_WAYPOINTS:
                self._arm_to(wp, max_dq=0.12, tol=0.1)
            self._arm_to(ARM_CARRY, max_dq=0.12)
        elif not to_carry:
            self._arm_to(ARM_CARRY, max_dq=0.12, tol=0.1)
            for wp in reversed(ARM_WAYPOINTS):
                self._arm_to(wp, max_dq=0.12, tol=0.1)
            self._arm_to(ARM_TUCK, max_dq=0.12)

    def _physical_pickup(self, name: str) -> ActionResult:
        sc = self.scene
        obj = sc.pickables[name]
        p = obj.pose.p[0].numpy().astype(np.float64)
        x, y, yaw = self.base_pose()
        in_fridge = sc.layout.objects[name].support == "fridge" and p[2] > 0.7 and p[2] < 0.85
        plan = None
        if not in_fridge:
            pre = self.ik(p, yaw, 0.15)
            grasp = self.ik(p, yaw, 0.0, seed=pre) if pre is not None else None
            lift = self.ik(p, yaw, 0.15, seed=grasp) if grasp is not None else None
            if lift is not None:
                plan = (pre, grasp, lift, None)
        if plan is None:
            a = math.atan2(p[1] - y, p[0] - x)
            pre = self.ik(p, a, 0.0, side=True, back=0.12)
            grasp = self.ik(p, a, 0.0, seed=pre, side=True) if pre is not None else None
            lift = self.ik(p, a, 0.04, seed=grasp, side=True) if grasp is not None else None
            back = self.ik(p, a, 0.04, seed=lift, side=True, back=0.15) if lift is not None else None
            if back is not None:
                plan = (pre, grasp, lift, back)
        if plan is None:
            return self._finish(False, f"no arm pose reaches {name} (IK failed)")
        snap = self.snapshot()
        pre, grasp, lift, back = plan
        self.grip = 0.05
        self._via_waypoints(to_carry=True)
        self._arm_to(pre)
        self._arm_to(grasp, max_dq=0.03)
        self.grip = -0.01
        self._apply_targets()
        for _ in range(10):
            self._control_step()
        self._arm_to(lift, max_dq=0.03)
        if back is not None:
            self._arm_to(back, max_dq=0.03)
        self._arm_to(ARM_CARRY)
        grasped = bool(sc.agent.is_grasping(obj).item())
        lifted = float(obj.pose.p[0, 2]) > p[2] + 0.05
        if not (grasped and lifted):
            steps = self._steps
            self.restore(snap)
            self._steps = steps
            return self._finish(False, f"the grasp of {name} slipped")
        sc.hold(name, magic=False)
        return self._finish(True)

    def _physical_put(self, obj: str, receptacle: str, place: np.ndarray) -> ActionResult:
        sc = self.scene
        yaw = self.base_pose()[2]
        pre = self.ik(place, yaw, 0.12, seed=ARM_CARRY)
        down = self.ik(place, yaw, 0.0, seed=pre) if pre is not None else None
        if down is None:
            return self._finish(False, f"no arm pose reaches {receptacle} (IK failed)")
        self._arm_to(pre)
        self._arm_to(down, max_dq=0.03)
        sc.release_held()
        self.grip = 0.05
        self._apply_targets()
        for _ in range(8):
            self._control_step()
        self._arm_to(pre, max_dq=0.05)
        self._via_waypoints(to_carry=False)
        ok = sc.on_receptacle(obj, receptacle)
        return self._finish(ok, "" if ok else f"{obj} did not come to rest on {receptacle}")
