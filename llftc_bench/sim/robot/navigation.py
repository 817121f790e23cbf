"""Navigation backends: how the executor moves Fetch's base and head.

A backend gets a target base pose (or head tilt) that :class:`~.executor.ActionExecutor`
has already worked out from the verb, and either reaches it or puts the world back as it
was and says why (AI2-THOR's semantics of a blocked move).

- :class:`PhysicalNavigation` (``physical``): closed-loop driving. Each control step
  (20 Hz, 5 PhysX substeps of 10 ms) a proportional loop on the base pose sets the
  holonomic base's velocity targets; a contact between the robot and anything but the
  floor aborts the move. The loop tracks a nominal grid pose, so drift does not
  accumulate over moves.
- :class:`TeleportNavigation` (``teleport``): the base joints are set along the path
  (every <= 10 cm or 15 degrees) and one PhysX substep per pose reports contacts
  (collision-checked poses, no dynamics).

:data:`~llftc_bench.sim.robot.backends.NAVIGATION_BACKENDS` maps each name to its class (the config's ``env.navigation``).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar

from llftc_bench.sim.perception import TILT_QIDX
from llftc_bench.sim.robot.drive import wrap

if TYPE_CHECKING:
    from llftc_bench.sim.robot.drive import ActionResult, FetchDrive
    from llftc_bench.sim.robot.undo import SceneUndo

#: the teleport backend also checks a pose this far past the target, covering the
#: physical backend's overshoot, so that a plan found with one backend replays on the other
TELEPORT_MARGIN = 0.02


class NavigationBackend:
    """Moves the base to a pose and the head to a tilt with one robot's ``drive``, undoing a
    blocked move with the scene's ``undo``."""

    name: ClassVar[str]

    def __init__(self, drive: FetchDrive, undo: SceneUndo):
        self.drive, self.undo = drive, undo

    def go(self, tx: float, ty: float, tyaw: float, n_checks: int) -> ActionResult:
        """Drive the base to ``(tx, ty, tyaw)``; ``n_checks`` poses along the way are
        collision-checked by a backend that does not simulate the motion."""
        raise NotImplementedError

    def tilt_head(self, tilt: float) -> ActionResult:
        """Bring the head to ``tilt`` (rad; its drive target is already set)."""
        raise NotImplementedError


class TeleportNavigation(NavigationBackend):
    """Collision-checked poses along the path, no dynamics (about 10x faster than physical)."""

    name = "teleport"

    def go(self, tx: float, ty: float, tyaw: float, n_checks: int) -> ActionResult:
        drive = self.drive
        snap = self.undo.snapshot()
        x0, y0, yaw0 = drive.nominal
        d = math.hypot(tx - x0, ty - y0)
        over = 1.0 + (TELEPORT_MARGIN / d if d > 0 else 0.0)
        for i in range(1, n_checks + 2):
            f = i / n_checks if i <= n_checks else over
            drive.teleport_base(x0 + (tx - x0) * f, y0 + (ty - y0) * f, yaw0 + wrap(tyaw - yaw0) * f)
            drive.substep()  # one substep to generate contacts
            hits = drive.contacts()
            if hits:
                self.undo.restore(snap)
                return drive.finish(False, drive.blocked(hits))
        drive.teleport_base(tx, ty, tyaw)  # undo the substeps' drift
        drive.sync_queries()
        drive.nominal = (tx, ty, tyaw)
        return drive.finish(True)

    def tilt_head(self, tilt: float) -> ActionResult:
        drive = self.drive
        q = drive.art.get_qpos()
        q[TILT_QIDX] = tilt
        drive.art.set_qpos(q)
        drive.sync_queries()
        return drive.finish(True)


class PhysicalNavigation(NavigationBackend):
    """Closed-loop driving of the holonomic base through PhysX (at most ``max_steps`` control steps)."""

    name = "physical"
    max_steps = 60

    def go(self, tx: float, ty: float, tyaw: float, n_checks: int) -> ActionResult:
        drive = self.drive
        snap = self.undo.snapshot()
        for _ in range(self.max_steps):
            x, y, yaw = drive.base_pose()
            qv = drive.art.get_qvel()
            if (math.hypot(tx - x, ty - y) < 0.005 and abs(wrap(tyaw - yaw)) < 0.01
                    and math.hypot(qv[0], qv[1]) < 0.02 and abs(qv[2]) < 0.05):
                drive.nominal = (tx, ty, tyaw)
                return drive.finish(True)
            drive.control_step(drive.track(tx, ty, tyaw))
            hits = drive.contacts()
            if hits:
                self.undo.restore(snap)
                return drive.finish(False, drive.blocked(hits))
        x, y, yaw = drive.base_pose()
        if math.hypot(tx - x, ty - y) < 0.02 and abs(wrap(tyaw - yaw)) < 0.03:
            drive.nominal = (tx, ty, tyaw)
            return drive.finish(True)
        self.undo.restore(snap)
        return drive.finish(False, f"did not reach the target pose (off by {math.hypot(tx - x, ty - y):.3f} m)")

    def tilt_head(self, tilt: float) -> ActionResult:
        drive = self.drive
        for _ in range(30):
            drive.control_step()
            if abs(float(drive.art.get_qpos()[TILT_QIDX]) - tilt) < 0.02:
                break
        return drive.finish(True)
