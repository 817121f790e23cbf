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
from llftc_bench.sim.scene.assets import DOOR_OPEN_ABOVE
from llftc_bench.sim.scene.household import HouseholdScene

TILT_QIDX = 6  # head_tilt_joint in Fetch's active joint order
_CACHE_MAX = 20_000  # entries of Perception's nearest-point cache (a few MB at most)


class Perception:
    """Reads a :class:`HouseholdScene` into state TensorDicts (keys in :mod:`.state`).

    Poses come from SAPIEN's PhysX components directly (not ManiSkill's batched torch
    wrappers), and :meth:`read` works out the camera pose, the robot pose and each object's
    point once per state; the arithmetic is the single-object tests' (:meth:`visible`,
    :meth:`reachable`), so both give the same answers to the last bit.
    """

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
        self._art = robot._objs[0]  # the PhysX articulation
        self._camera = scene.agent.head_camera_link._objs[0]  # PhysX link components
        self._shoulder = robot.links_map["shoulder_pan_link"]._objs[0]
        self._px = scene.scene.px
        # each piece of furniture's top: centre, rotation, the clip box of nearest_point, height
        self._tops = {}
        for name in scene.furniture_names:
            c, h, yaw = scene.support_frame(name)
            R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
            self._tops[name] = (c, R, -h + 0.08, np.maximum(h - 0.08, -h + 0.08), scene.support_height(name))
        self._names = scene.object_names
        self._furniture_points = {n: scene.reference_point(n) for n in scene.furniture_names}
        #: (furniture, x, y) -> its nearest top point from base position (x, y): the lattice's
        #: positions repeat, so most reads find it here (cleared when it grows past _CACHE_MAX)
        self._nearest_cache: dict[tuple[str, float, float], np.ndarray] = {}
        #: squared distance beyond which a point is out of view whatever float32 rounding does
        #: (the exact test's error is below 1e-5 m; the margin is 1 mm)
        self._far2 = (self.vis_dist + 1e-3) ** 2

    # ------------------------------------------------------------------ geometry
    def base_pose(self) -> tuple[float, float, float]:
        q = self._art.qpos
        return float(q[0]), float(q[1]), float(q[2])

    def object_point(self, name: str) -> np.ndarray:
        """An object's reference point (see the ``object_pos`` key)."""
        return self.scene.reference_point(name)

    def nearest_point(self, name: str) -> np.ndarray:
        """For furniture, the point of its top closest to the robot (8 cm inside the edge);
        for everything else its reference point."""
        x, y, _ = self.base_pose()
        return self._nearest(name, x, y)

    def _nearest(self, name: str, x: float, y: float) -> np.ndarray:
        top = self._tops.get(name)
        if top is None:
            return self.object_point(name)
        key = (name, x, y)
        hit = self._nearest_cache.get(key)
        if hit is not None:
            return hit.copy()
        c, R, lo, hi, height = top
        local = np.clip(R.T @ (np.array([x, y]) - c), lo, hi)
        xy = c + R @ np.asarray(local, dtype=float)  # HouseholdScene.support_point's arithmetic
        out = np.array([xy[0], xy[1], height])
        if len(self._nearest_cache) >= _CACHE_MAX:
            self._nearest_cache.clear()
        self._nearest_cache[key] = out
        return out.copy()

    # ------------------------------------------------------------------ tests
    def _skip(self) -> set[str]:
        """Entities a ray passes through: the robot's links and a held object."""
        sc = self.scene
        return self.robot_entities | sc.entity_names[sc.held] if sc.held is not None else self.robot_entities

    def visible(self, name: str) -> bool:
        x, y, _ = self.base_pose()
        cam = self._camera.entity_pose  # SAPIEN camera convention: x forward, y left, z up
        return self._visible(name, self._nearest(name, x, y), cam.inv(), np.asarray(cam.p, dtype=np.float32),
                             self._skip())

    def _visible(self, name: str, p: np.ndarray, cam_inv: sapien.Pose, origin: np.ndarray, skip: set[str]) -> bool:
        """Whether point ``p`` of object ``name`` is in view of the camera (``cam_inv``: its
        inverse pose, ``origin``: its position) and not occluded."""
        ox, oy, oz = origin.tolist()
        px, py, pz = p.tolist()
        if (px - ox) ** 2 + (py - oy) ** 2 + (pz - oz) ** 2 > self._far2:
            return False  # out of range: the exact test below says so too, for more
        pc = np.asarray((cam_inv * sapien.Pose(p)).p)
        dist = float(np.sqrt(pc.dot(pc)))  # np.linalg.norm's arithmetic
        if pc[0] <= 0.05 or dist > self.vis_dist:
            return False
        if abs(np.arctan2(pc[1], pc[0])) > self.half_hfov or abs(np.arctan2(pc[2], pc[0])) > self.half_vfov:
            return False
        d = ((p - origin) / dist).astype(np.float32)
        targets = self.scene.entity_names[name]
        remaining = dist + 0.05
        for _ in range(8):
            hit = self._px.raycast(origin, d, remaining)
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
        return self._reachable(self.nearest_point(name), self._shoulder.entity_pose.p)

    def _reachable(self, p: np.ndarray, sh: np.ndarray) -> bool:
        return bool(np.linalg.norm(p[:2] - sh[:2]) < self.reach_dist and 0.2 < p[2] < 1.5)

    # ------------------------------------------------------------------ the state
    def read(self) -> TensorDict:
        """The state TensorDict of the current simulator state."""
        sc = self.scene
        names = self._names
        q = self._art.qpos
        x, y, yaw = float(q[0]), float(q[1]), float(q[2])
        cam = self._camera.entity_pose
        cam_inv, origin, skip = cam.inv(), np.asarray(cam.p, dtype=np.float32), self._skip()
        sh = self._shoulder.entity_pose.p
        points = [self._nearest(n, x, y) for n in names]
        vis = [self._visible(n, p, cam_inv, origin, skip) for n, p in zip(names, points, strict=True)]
        reach = [v and self._reachable(p, sh) for v, p in zip(vis, points, strict=True)]
        furniture = self._furniture_points
        pos = np.array([furniture[n] if n in furniture else p for n, p in zip(names, points, strict=True)])
        door_open = sc.door_angle > DOOR_OPEN_ABOVE
        objects = sc.objects
        # one float and one bool array, the keys are views of their rows (each key its own
        # elements); _new_unsafe: these keys and shapes are what the state is, nothing to check
        f = np.array([x, y, float(cam.p[2]), np.arctan2(np.sin(yaw), np.cos(yaw)), float(q[TILT_QIDX])],
                     dtype=np.float32)
        flags = np.array([vis, reach, [n == sc.held for n in names],
                          [door_open and n in objects.openable for n in names],
                          [sc.light_on and n in objects.toggleable for n in names]], dtype=bool)
        return TensorDict._new_unsafe({
            S.AGENT_POS: torch.from_numpy(f[:3]), S.HEADING: torch.from_numpy(f[3:4]),
            S.HEAD_TILT: torch.from_numpy(f[4:5]),
            S.VISIBLE: torch.from_numpy(flags[0]), S.REACHABLE: torch.from_numpy(flags[1]),
            S.OBJECT_POS: torch.from_numpy(pos.astype(np.float32)),
            S.HELD: torch.from_numpy(flags[2]), S.IS_OPEN: torch.from_numpy(flags[3]),
            S.IS_ON: torch.from_numpy(flags[4]),
        }, batch_size=torch.Size([]))
