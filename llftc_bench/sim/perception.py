"""What the robot perceives: visibility, reachability and the state TensorDict.

Visibility (paper section 3.1, "visible objects"): an object's reference point lies in
the head camera's frustum (90 x 70 degrees), within ``visibility_distance`` (AI2-THOR's
1.5 m), and a PhysX ray cast from the camera reaches the object before anything else
(the robot's own links and a held object are skipped). Reachability: visible, and the
point lies within ``interaction_distance`` of the shoulder in the horizontal plane and
between 0.2 m and 1.5 m high. The paper's AI2-THOR interaction distance (0.25 m of the
agent's hand) does not transfer to a 1 m arm; the default is the arm's reach (1.0 m).
"""
from __future__ import annotations

import numpy as np
import sapien
import torch
from tensordict import TensorDict

from llftc_bench.sim import state as S
from llftc_bench.sim.household import HouseholdScene

TILT_QIDX = 6  # head_tilt_joint in Fetch's active joint order


class Perception:
    """Reads a :class:`HouseholdScene` into state TensorDicts (keys in :mod:`.state`)."""

    def __init__(self, scene: HouseholdScene, visibility_distance: float = 1.5,
                 interaction_distance: float = 1.0, hfov_deg: float = 90.0, vfov_deg: float = 70.0):
        if visibility_distance <= 0 or interaction_distance <= 0:
            raise ValueError(f"visibility_distance={visibility_distance} and interaction_distance="
                             f"{interaction_distance} must be positive (metres), e.g. 1.5 and 1.0")
        self.scene = scene
        self.vis_dist = visibility_distance
        self.reach_dist = interaction_distance
        self.half_hfov = np.deg2rad(hfov_deg) / 2
        self.half_vfov = np.deg2rad(vfov_deg) / 2
        robot = scene.agent.robot
        self.robot_entities = {lk._objs[0].entity.name for lk in robot.links}
        self._camera_link = scene.agent.head_camera_link
        self._shoulder = robot.links_map["shoulder_pan_link"]

    # ------------------------------------------------------------------ geometry
    def base_pose(self) -> tuple[float, float, float]:
        q = self.scene.agent.robot.get_qpos()[0, :3].numpy()
        return float(q[0]), float(q[1]), float(q[2])

    def object_point(self, name: str) -> np.ndarray:
        """An object's reference point (see the ``object_pos`` key)."""
        return self.scene.reference_point(name)

    def nearest_point(self, name: str) -> np.ndarray:
        """For furniture, the point of its top closest to the robot (8 cm inside the edge);
        for everything else its reference point."""
        sc = self.scene
        if name in sc.furniture_names:
            c, h, yaw = sc.support_frame(name)
            x, y, _ = self.base_pose()
            R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
            local = np.clip(R.T @ (np.array([x, y]) - c), -h + 0.08, np.maximum(h - 0.08, -h + 0.08))
            return sc.support_point(name, local)
        return self.object_point(name)

    # ------------------------------------------------------------------ tests
    def visible(self, name: str) -> bool:
        sc = self.scene
        cam = self._camera_link.pose.sp  # SAPIEN camera convention: x forward, y left, z up
        p = self.nearest_point(name)
        pc = np.asarray((cam.inv() * sapien.Pose(p)).p)
        dist = float(np.linalg.norm(pc))
        if pc[0] <= 0.05 or dist > self.vis_dist:
            return False
        if abs(np.arctan2(pc[1], pc[0])) > self.half_hfov or abs(np.arctan2(pc[2], pc[0])) > self.half_vfov:
            return False
        origin = np.asarray(cam.p, dtype=np.float32)
        d = ((p - origin) / dist).astype(np.float32)
        targets = sc.entity_names[name]
        skip = set(self.robot_entities)
        if sc.held is not None:
            skip |= sc.entity_names[sc.held]
        remaining = dist + 0.05
        for _ in range(8):
            hit = sc.scene.px.raycast(origin, d, remaining)
            if hit is None:
                return False
            en = hit.component.entity.name
            if en in targets:
                return True
            if en not in skip:
                return False  # occluded
            step = hit.distance + 1e-3
            origin = origin + d * step
            remaining -= step
        return False

    def reachable(self, name: str, visible: bool | None = None) -> bool:
        if visible is False or (visible is None and not self.visible(name)):
            return False
        p = self.nearest_point(name)
        sh = self._shoulder.pose.p[0].numpy()
        return bool(np.linalg.norm(p[:2] - sh[:2]) < self.reach_dist and 0.2 < p[2] < 1.5)

    # ------------------------------------------------------------------ the state
    def read(self) -> TensorDict:
        """The state TensorDict of the current simulator state."""
        sc = self.scene
        names = sc.object_names
        x, y, yaw = self.base_pose()
        cam_z = float(self._camera_link.pose.p[0, 2])
        vis = [self.visible(n) for n in names]
        reach = [self.reachable(n, v) for n, v in zip(names, vis, strict=True)]
        pos = np.stack([self.object_point(n) for n in names])
        tilt = float(sc.agent.robot.get_qpos()[0, TILT_QIDX])
        return TensorDict({
            S.AGENT_POS: torch.tensor([x, y, cam_z], dtype=torch.float32),
            S.HEADING: torch.tensor([np.arctan2(np.sin(yaw), np.cos(yaw))], dtype=torch.float32),
            S.HEAD_TILT: torch.tensor([tilt], dtype=torch.float32),
            S.VISIBLE: torch.tensor(vis, dtype=torch.bool),
            S.REACHABLE: torch.tensor(reach, dtype=torch.bool),
            S.OBJECT_POS: torch.as_tensor(pos, dtype=torch.float32),
            S.HELD: torch.tensor([n == sc.held for n in names], dtype=torch.bool),
            S.IS_OPEN: torch.tensor([sc.is_open(n) for n in names], dtype=torch.bool),
            S.IS_ON: torch.tensor([sc.is_on(n) for n in names], dtype=torch.bool),
        }, batch_size=[])
