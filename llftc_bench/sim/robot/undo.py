"""Putting a scene back as it was: the snapshot a failed action is undone with (AI2-THOR's
semantics) and Eq. 4's lookahead restores.

:class:`SceneUndo` captures the scene's dynamic state (:class:`~.physx_state.PhysxState`),
what the scene keeps beside PhysX (the switch, what is held and how) and the drive targets
of :class:`~.drive.FetchDrive`, and applies them back. The executor owns one; the navigation
and grasp backends get it (with the drive) to undo a motion that failed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from llftc_bench.sim.robot.drive import FetchDrive
from llftc_bench.sim.robot.physx_state import PhysxState, State
from llftc_bench.sim.scene.household import HouseholdScene


@dataclass
class Snapshot:
    """Everything needed to put the scene and the drive targets back exactly as they were."""

    sim: State  # the scene's dynamic state (PhysxState.capture: what ManiSkill's get_state_dict holds)
    light_on: bool
    held: str | None
    held_magic: bool
    nominal: tuple[float, float, float]
    arm_target: np.ndarray
    body_target: np.ndarray
    grip: float
    door_target: float


class SceneUndo:
    """Snapshots of ``sim_env`` and ``drive``'s targets, and their restores."""

    def __init__(self, sim_env: HouseholdScene, drive: FetchDrive):
        self.sim_env, self.drive = sim_env, drive
        self.physx_state = PhysxState(sim_env.scene)

    def snapshot(self) -> Snapshot:
        sim, d = self.sim_env, self.drive
        return Snapshot(self.physx_state.capture(), sim.light_on, sim.held, sim.held_magic, d.nominal,
                        d.arm_target.copy(), d.body_target.copy(), d.grip, d.door_target)

    def restore(self, snap: Snapshot) -> None:
        """Put the scene and the drive targets back as ``snap`` has them (the action's step
        counts are kept)."""
        sim, d = self.sim_env, self.drive
        if sim.held != snap.held or sim.held_magic != snap.held_magic:
            sim.release_held()
            if snap.held is not None:
                sim.hold(snap.held, magic=snap.held_magic)
        self.physx_state.apply(snap.sim)
        sim.light_on = snap.light_on
        d.nominal = snap.nominal
        d.arm_target, d.body_target = snap.arm_target.copy(), snap.body_target.copy()
        d.grip, d.door_target = snap.grip, snap.door_target
        d.apply_targets()
        sim.hold_door(d.door_target)
        d.sync_queries()


__all__ = ["SceneUndo", "Snapshot"]
