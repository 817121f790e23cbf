"""What a household scene's objects are and what happens to them, read and set on SAPIEN.

:class:`SceneProps` is the part of :class:`~llftc_bench.sim.scene.household.HouseholdScene` that the
executor, perception and the goal predicates (:mod:`llftc_bench.sim.goals`) use once the room is built: the
supports' top surfaces, each object's reference point, the fridge door and the light
switch (open / on), and holding an object (magically or by friction). It reads the SAPIEN
objects behind ManiSkill's wrappers, which ``HouseholdScene._build_room`` sets
(``_pickable_entities``, ``_fridge_px``, ...): the wrappers build batched torch tensors for
every pose, too slow on the per-action path.
"""
from __future__ import annotations

import numpy as np
import sapien
import torch

from llftc_bench.sim.scene import assets
from llftc_bench.sim.scene.assets import DOOR_OPEN_ABOVE, FRIDGE_SHELF, HANDLE_IN_DOOR, rot2
from llftc_bench.sim.scene.catalog import FRIDGE, LIGHT_SWITCH, PICKABLE_KINDS, SceneObjects
from llftc_bench.sim.scene.layout import SceneLayout

#: collision group-2 bit shared by the robot and a held object, so they ignore each other
HOLD_BIT = 28


class SceneProps:
    """Supports, reference points, the openable and the toggleable, and holding (module docstring).

    ``held`` names the object in the hand (None: empty), ``held_magic`` how it is held,
    ``light_on`` the switch's logical state.
    """

    layout: SceneLayout
    objects: SceneObjects
    held: str | None
    held_magic: bool
    light_on: bool

    # ------------------------------------------------------------------ geometry
    def support_height(self, support: str) -> float:
        return FRIDGE_SHELF if support == FRIDGE else self.layout.furniture_by_name[support].height

    def support_frame(self, support: str) -> tuple[np.ndarray, np.ndarray, float]:
        """(centre xy, half size xy, yaw) of a support's top surface."""
        if support == FRIDGE:
            yaw = self.layout.fridge_yaw
            c = np.asarray(self.layout.fridge_center) + rot2(yaw) @ np.array([-0.03, 0.0])
            return c, np.array([0.22, 0.25]), yaw
        f = self.layout.furniture_by_name[support]
        return np.asarray(f.center, dtype=float), np.asarray(f.half_size, dtype=float), f.yaw

    def support_point(self, support: str, local_xy=(0.0, 0.0)) -> np.ndarray:
        """World point on a support's top surface at ``local_xy`` from its centre."""
        c, _, yaw = self.support_frame(support)
        xy = c + rot2(yaw) @ np.asarray(local_xy, dtype=float)
        return np.array([xy[0], xy[1], self.support_height(support)])

    def object_half_height(self, name: str) -> float:
        return assets.half_height(PICKABLE_KINDS[name])

    def upright(self, name: str) -> list[float]:
        return assets.upright(PICKABLE_KINDS[name])

    def reference_point(self, name: str) -> np.ndarray:
        """An object's reference point (the ``object_pos`` state key): a pickable object's
        centre, the fridge's handle, the switch's plate, a piece of furniture's top centre."""
        if name in self._pickable_entities:
            return self._pickable_entities[name].pose.p.astype(np.float64)
        if name == FRIDGE:
            return np.asarray((self._door_link_px.entity_pose * HANDLE_IN_DOOR).p, dtype=np.float64)
        if name == LIGHT_SWITCH:
            return self._switch_entity.pose.p.astype(np.float64)
        return self.support_point(name)

    def on_receptacle(self, obj: str, receptacle: str) -> bool:
        """Whether ``obj`` rests on ``receptacle``'s top (within its footprint, at its height)."""
        p = self._pickable_entities[obj].pose.p
        c, h, yaw = self.support_frame(receptacle)
        local = rot2(yaw).T @ (p[:2] - c)
        z_ok = abs(p[2] - self.support_height(receptacle) - self.object_half_height(obj)) < 0.03
        return bool(np.all(np.abs(local) <= h) and z_ok)

    def on_floor(self, obj: str) -> bool:
        """Whether pickable ``obj``'s centre is within 3 cm of where it would rest on the floor."""
        return float(self._pickable_entities[obj].pose.p[2]) < self.object_half_height(obj) + 0.03

    # ------------------------------------------------------------------ the openable and the toggleable
    @property
    def door_angle(self) -> float:
        """The fridge door's angle (rad, 0 = closed)."""
        return float(self._fridge_px.qpos[0])

    def is_open(self, name: str) -> bool:
        """Whether openable object ``name`` is open (False for anything not openable)."""
        return name in self.objects.openable and self.door_angle > DOOR_OPEN_ABOVE

    def is_on(self, name: str) -> bool:
        """Whether toggleable object ``name`` is on (False for anything not toggleable)."""
        return name in self.objects.toggleable and self.light_on

    def set_door_angle(self, angle: float) -> None:
        """Put the door of the openable object at ``angle`` (rad), at rest."""
        self._fridge_px.qpos = np.array([angle], dtype=np.float32)
        self._fridge_px.qvel = np.zeros(1, dtype=np.float32)

    def hold_door(self, angle: float) -> None:
        """A stiff position drive holds the door at ``angle`` (where the last Open/Close left it)."""
        self._door_joint_px.set_drive_properties(200.0, 40.0, 200.0, "force")
        self._door_joint_px.drive_target = np.array([angle], dtype=np.float32)

    # ------------------------------------------------------------------ holding
    def hold(self, name: str, magic: bool = True) -> None:
        """Mark ``name`` as held. ``magic`` (like AI2-THOR's pickup): the object becomes
        kinematic and rides with the gripper, and it and the robot ignore each other's
        collisions. Otherwise the fingers hold it by friction (it stays dynamic)."""
        self.held, self.held_magic = name, magic
        if magic:
            obj = self.pickables[name]
            obj.set_collision_group_bit(group=2, bit_idx=HOLD_BIT, bit=1)
            for b in obj._bodies:
                b.kinematic = True
            self.carry_held()

    def carry_held(self) -> None:
        """Put a magically held object at the gripper (call after the robot moved)."""
        if self.held is None or not self.held_magic:
            return
        tcp = self._tcp_px.entity_pose
        self._pickable_entities[self.held].pose = sapien.Pose(np.asarray((tcp * sapien.Pose([0.02, 0, 0])).p),
                                                             self.upright(self.held))

    def place_held(self, pose: sapien.Pose) -> None:
        """Put the held object at ``pose``, at rest (the executor carries a friction-held
        object along when it teleports the base)."""
        obj = self.pickables[self.held]
        obj.set_pose(pose)
        obj.set_linear_velocity(torch.zeros(1, 3))
        obj.set_angular_velocity(torch.zeros(1, 3))

    def release_held(self) -> None:
        """Let go of the held object (it becomes dynamic again where it is)."""
        if self.held is None:
            return
        obj = self.pickables[self.held]
        if self.held_magic:
            for b in obj._bodies:
                b.kinematic = False
            obj.set_collision_group_bit(group=2, bit_idx=HOLD_BIT, bit=0)
        obj.set_linear_velocity(torch.zeros(1, 3))
        obj.set_angular_velocity(torch.zeros(1, 3))
        self.held = None
