"""Grasp backends: how the executor picks an object up and puts it down.

The executor checks that the action can happen at all (the hand is empty, the object is
pickable, visible and reachable, the receptacle open, ...) and works out where a put
object goes; a backend then moves the object.

- :class:`MagicGrasp` (``magic``): like AI2-THOR's PickupObject, the object is attached
  to the gripper (kinematic, ignoring the robot's collisions); the arm stays tucked.
- :class:`PhysicalGrasp` (``physical``): inverse kinematics (Pinocchio, joint limits
  checked, several seeds) moves the arm to a top-down (or, for an object on a shelf
  inside an openable receptacle, side) grasp, the fingers close and friction holds the
  object. Reliable for objects on tables and counters.

:data:`~llftc_bench.sim.robot.backends.GRASP_BACKENDS` maps each name to its class (the config's ``env.grasp``).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import sapien

from llftc_bench.sim.robot.drive import wrap
from llftc_bench.sim.robot.fetch import ARM_CARRY, ARM_LIMITS, ARM_TUCK, ARM_WAYPOINTS

if TYPE_CHECKING:
    from llftc_bench.sim.robot.drive import ActionResult, FetchDrive
    from llftc_bench.sim.robot.undo import SceneUndo

QY90 = sapien.Pose(q=[0.7071068, 0, 0.7071068, 0])  # gripper x-axis -> world -z (top-down)
CONTINUOUS_ARM_JOINTS = (2, 4, 6)
#: height band (m) of an object on the shelf inside an openable receptacle (grasped from the side)
SHELF_BAND = (0.7, 0.85)


class GraspBackend:
    """Moves an object into and out of the gripper with one robot's ``drive``, undoing a failed
    grasp with the scene's ``undo``."""

    name: ClassVar[str]

    def __init__(self, drive: FetchDrive, undo: SceneUndo):
        self.drive, self.undo = drive, undo

    def pickup(self, name: str) -> ActionResult:
        """Take pickable ``name`` (visible and reachable, the hand empty) into the hand."""
        raise NotImplementedError

    def put(self, obj: str, receptacle: str, place: np.ndarray) -> ActionResult:
        """Set the held ``obj`` down at ``place`` (its centre, on ``receptacle``'s top)."""
        raise NotImplementedError


class MagicGrasp(GraspBackend):
    """AI2-THOR's attach-to-the-gripper pickup and a placed put."""

    name = "magic"

    def pickup(self, name: str) -> ActionResult:
        drive = self.drive
        drive.sim_env.hold(name, magic=True)
        drive.control_step()
        return drive.finish(True)

    def put(self, obj: str, receptacle: str, place: np.ndarray) -> ActionResult:
        drive = self.drive
        sim = drive.sim_env
        sim.release_held()
        sim.pickables[obj].set_pose(sapien.Pose(place, sim.upright(obj)))
        for _ in range(3):
            drive.control_step()
        ok = sim.on_receptacle(obj, receptacle)
        return drive.finish(ok, "" if ok else f"{obj} did not come to rest on {receptacle}")


class PhysicalGrasp(GraspBackend):
    """Inverse kinematics, closing fingers and friction (see the module docstring)."""

    name = "physical"

    def __init__(self, drive: FetchDrive, undo: SceneUndo):
        super().__init__(drive, undo)
        self._pinocchio = None

    @property
    def pinocchio(self):
        if self._pinocchio is None:
            robot = self.drive.sim_env.agent.robot
            self._pinocchio = robot.create_pinocchio_model()
            self._gripper_link = [lk.name for lk in robot.links].index("gripper_link")
        return self._pinocchio

    def ik(self, p: np.ndarray, yaw: float, dz: float = 0.0, seed: np.ndarray | None = None,
           side: bool = False, back: float = 0.0) -> np.ndarray | None:
        """Arm joints putting the gripper at ``p`` (+dz): top-down, or from the side along
        ``yaw`` backed off by ``back``. Pinocchio's CLIK ignores joint limits and wraps
        continuous joints, so results are checked against the limits over several seeds."""
        drive = self.drive
        pm = self.pinocchio
        qfull = drive.art.get_qpos().astype(np.float64)
        qz = [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)]
        if side:
            goal = sapien.Pose([p[0] - back * math.cos(yaw), p[1] - back * math.sin(yaw), p[2] + dz], qz)
        else:
            goal = sapien.Pose([p[0], p[1], p[2] + dz], qz) * QY90
        mask = np.zeros(len(qfull), dtype=np.int32)
        mask[drive.arm_idx] = 1
        seeds = ([seed] if seed is not None else []) + [ARM_CARRY, qfull[drive.arm_idx]]
        for sd in seeds:
            q0 = qfull.copy()
            q0[drive.arm_idx] = sd
            q, ok, _ = pm.compute_inverse_kinematics(self._gripper_link, goal, initial_qpos=q0,
                                                     active_qmask=mask, max_iterations=300)
            qa = np.asarray(q)[drive.arm_idx].copy()
            for i in CONTINUOUS_ARM_JOINTS:
                qa[i] = sd[i] + wrap(qa[i] - sd[i])
            if ok and np.all(qa >= ARM_LIMITS[:, 0]) and np.all(qa <= ARM_LIMITS[:, 1]):
                return qa
        return None

    def _arm_to(self, q_arm: np.ndarray, max_dq: float = 0.08, tol: float = 0.02) -> None:
        drive = self.drive
        start = drive.art.get_qpos()[drive.arm_idx]
        n = max(1, math.ceil(float(np.max(np.abs(q_arm - start))) / max_dq))
        for i in range(1, n + 1):
            drive.arm_target = start + (q_arm - start) * i / n
            drive.apply_targets()
            drive.control_step()
        for _ in range(40):
            if np.max(np.abs(drive.art.get_qpos()[drive.arm_idx] - q_arm)) < tol:
                break
            drive.control_step()

    def _via_waypoints(self, to_carry: bool) -> None:
        drive = self.drive
        tucked = np.max(np.abs(drive.art.get_qpos()[drive.arm_idx] - ARM_TUCK)) < 0.1
        if to_carry and tucked:
            for wp in ARM_WAYPOINTS:
                self._arm_to(wp, max_dq=0.12, tol=0.1)
            self._arm_to(ARM_CARRY, max_dq=0.12)
        elif not to_carry:
            self._arm_to(ARM_CARRY, max_dq=0.12, tol=0.1)
            for wp in reversed(ARM_WAYPOINTS):
                self._arm_to(wp, max_dq=0.12, tol=0.1)
            self._arm_to(ARM_TUCK, max_dq=0.12)

    def _plan(self, name: str, p: np.ndarray) -> tuple | None:
        """(pre, grasp, lift, back) arm poses: top-down (back None), or from the side for an
        object on the shelf inside an openable receptacle or where top-down fails."""
        drive = self.drive
        sim = drive.sim_env
        x, y, yaw = drive.base_pose()
        on_shelf = (sim.layout.objects[name].support in sim.objects.openable
                    and SHELF_BAND[0] < p[2] < SHELF_BAND[1])
        if not on_shelf:
            pre = self.ik(p, yaw, 0.15)
            grasp = self.ik(p, yaw, 0.0, seed=pre) if pre is not None else None
            lift = self.ik(p, yaw, 0.15, seed=grasp) if grasp is not None else None
            if lift is not None:
                return pre, grasp, lift, None
        a = math.atan2(p[1] - y, p[0] - x)
        pre = self.ik(p, a, 0.0, side=True, back=0.12)
        grasp = self.ik(p, a, 0.0, seed=pre, side=True) if pre is not None else None
        lift = self.ik(p, a, 0.04, seed=grasp, side=True) if grasp is not None else None
        back = self.ik(p, a, 0.04, seed=lift, side=True, back=0.15) if lift is not None else None
        return (pre, grasp, lift, back) if back is not None else None

    def pickup(self, name: str) -> ActionResult:
        drive = self.drive
        sim = drive.sim_env
        obj = sim.pickables[name]
        p = obj.pose.p[0].numpy().astype(np.float64)
        plan = self._plan(name, p)
        if plan is None:
            return drive.finish(False, f"no arm pose reaches {name} (IK failed)")
        snap = self.undo.snapshot()
        pre, grasp, lift, back = plan
        drive.grip = 0.05
        self._via_waypoints(to_carry=True)
        self._arm_to(pre)
        self._arm_to(grasp, max_dq=0.03)
        drive.grip = -0.01
        drive.apply_targets()
        for _ in range(10):
            drive.control_step()
        self._arm_to(lift, max_dq=0.03)
        if back is not None:
            self._arm_to(back, max_dq=0.03)
        self._arm_to(ARM_CARRY)
        grasped = bool(sim.agent.is_grasping(obj).item())
        lifted = float(obj.pose.p[0, 2]) > p[2] + 0.05
        if not (grasped and lifted):
            self.undo.restore(snap)
            return drive.finish(False, f"the grasp of {name} slipped")
        sim.hold(name, magic=False)
        return drive.finish(True)

    def put(self, obj: str, receptacle: str, place: np.ndarray) -> ActionResult:
        drive = self.drive
        sim = drive.sim_env
        yaw = drive.base_pose()[2]
        pre = self.ik(place, yaw, 0.12, seed=ARM_CARRY)
        down = self.ik(place, yaw, 0.0, seed=pre) if pre is not None else None
        if down is None:
            return drive.finish(False, f"no arm pose reaches {receptacle} (IK failed)")
        self._arm_to(pre)
        self._arm_to(down, max_dq=0.03)
        sim.release_held()
        drive.grip = 0.05
        drive.apply_targets()
        for _ in range(8):
            drive.control_step()
        self._arm_to(pre, max_dq=0.05)
        self._via_waypoints(to_carry=False)
        ok = sim.on_receptacle(obj, receptacle)
        return drive.finish(ok, "" if ok else f"{obj} did not come to rest on {receptacle}")
