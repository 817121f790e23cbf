"""Household scenes for Fetch, built from primitives (no downloaded assets).

``HouseholdScene`` is a ManiSkill ``BaseEnv`` that builds a room from a
:class:`~llftc_bench.sim.layout.SceneLayout`: a floor, four walls, the furniture, the
layout's pickable objects, the fridge and the light switch (a static plate with a
logical on/off state), from the primitives of :mod:`.assets`; what each object can do is
in :mod:`.catalog` (``HouseholdScene.objects``). It runs with
``sim_backend="cpu"``, ``render_backend="none"`` (or ``"cpu"`` for camera images).

The five shipped scenes are subclasses registered as ``LLfTC-<Scene>-v0``; any scene
file runs as ``gym.make("LLfTC-Household-v0", layout="path/to/scene.yaml")``.

ManiSkill's task API: the scene is given its goal task (``goal=``: a goal-task name such as
``"pickup_apple"``, a JSON path, or the JSON's decoded list of sub-goals; default the scene
file's ``task``); :meth:`HouseholdScene.evaluate` reports ``success`` (every sub-goal reached,
in order, as :class:`~llftc_bench.env.llftc_env.LLfTCEnv` counts them), ``fail`` (a pickable
object of the goal task lies on the floor before success: dropped, nothing can reach it
again),
``goal_progress`` (sub-goals reached) and ``light_on``, so gymnasium's ``info["success"]``
works. The dense reward is ``goal_progress`` (normalised: divided by the number of
sub-goals). ``max_episode_steps`` is :data:`~llftc_bench.sim.registration.MAX_EPISODE_STEPS`
= 200, the paper's verb budget: one episode step is one verb of the vocabulary, executed by
:class:`~llftc_bench.sim.verbs.VerbWrapper` (ManiSkill's own ``step`` drives the robot's
joints for one control step and is not how the benchmark acts).

What is randomised by the episode seed: the robot's start position (uniform within
+- ``jitter.position`` metres on x and y) and heading (+- ``jitter.yaw``), and each
pickable object's place on its support (+- ``jitter.position`` on both axes). A test
episode passes ``options={"start_pose": (x, y, yaw), "object_spread": m}`` (from
:mod:`llftc_bench.env.start`): the robot starts at that pose and each pickable at its offset
+- m, inside its support's top and apart from the others on it.

Pitfalls handled here: the ground ignores Fetch's wheel and base collision bits (or the
base rubs the floor); the arm starts tucked (the "rest" pose hits walls); a sphere is damped
(PhysX has no rolling friction).
"""
from __future__ import annotations

import numpy as np
import sapien
import torch
from mani_skill.agents.robots.fetch import FETCH_BASE_COLLISION_BIT, FETCH_WHEELS_COLLISION_BIT
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils.building import actors
from mani_skill.utils.building.ground import build_ground
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs import Pose
from mani_skill.utils.structs.types import SimConfig

from llftc_bench.sim import assets
from llftc_bench.sim.assets import DOOR_OPEN_ABOVE, FRIDGE_SHELF, HANDLE_IN_DOOR, WALL_H, WALL_T, rot2
from llftc_bench.sim.catalog import FRIDGE, LIGHT_SWITCH, PICKABLE_KINDS, SceneObjects, scene_objects
from llftc_bench.sim.fetch import ARM_TUCK, LLfTCFetch
from llftc_bench.sim.headless import cpu_scene_without_renderer, without_render_materials
from llftc_bench.sim.layout import SceneLayout, load_layout
from llftc_bench.sim.registration import MAX_EPISODE_STEPS, release

#: collision group-2 bit shared by the robot and a held object, so they ignore each other
HOLD_BIT = 28
#: metres a test episode's pickable stays inside its support's top edge, and apart from another on it
PLACE_MARGIN = 0.08
PLACE_APART = 0.15


class HouseholdScene(BaseEnv):
    """A household room from a layout file, with the Fetch robot (``llftc_fetch``).

    Objects (``object_names``, the index of every per-object state entry): the pickable
    objects of the layout, ``fridge``, ``light_switch``, then the furniture in file order.
    """

    SUPPORTED_ROBOTS = ["llftc_fetch"]
    agent: LLfTCFetch
    layout_name: str | None = None  # set by the registered subclasses

    def __init__(self, *args, layout: str | SceneLayout | None = None, robot_uids="llftc_fetch",
                 camera_size: int = 128, goal: str | list | None = None, **kwargs):
        layout = layout if layout is not None else self.layout_name
        if layout is None:
            raise ValueError("LLfTC-Household-v0 needs layout=<scene name or .yaml path>, "
                             "e.g. gym.make('LLfTC-Household-v0', layout='configs/scenes/kitchen.yaml')")
        self.layout = layout if isinstance(layout, SceneLayout) else load_layout(layout)
        self.camera_size = camera_size
        lay = self.layout
        #: the scene's objects by capability (:mod:`.catalog`)
        self.objects: SceneObjects = scene_objects(lay)
        self.pickable_names = tuple(lay.objects)
        self.furniture_names = tuple(f.name for f in lay.furniture)
        self.object_names = self.objects.names
        self.receptacle_names = self.objects.receptacle_names
        self.light_on = False
        self.held: str | None = None
        self.held_magic = True
        #: the goal task's sub-goals as (object, status, receptacle), what evaluate() checks
        self.goal = goal_predicates(goal if goal is not None else lay.default_goal, self.object_names)
        self.goal_progress = 0
        with cpu_scene_without_renderer():  # no sapien.Device("cpu"), no Vulkan (.headless)
            super().__init__(*args, robot_uids=robot_uids, **kwargs)

    # ------------------------------------------------------------------ configs
    @property
    def _default_sim_config(self):
        return SimConfig(sim_freq=100, control_freq=20)

    @property
    def _default_sensor_configs(self):
        return []  # the state abstraction needs no camera; see head_camera_config for videos

    @property
    def _default_human_render_camera_configs(self):
        L, W = self.layout.room
        h = max(L, W) * 1.1
        pose = sapien.Pose(p=[0, -0.01, h], q=[0.7071068, 0, 0.7071068, 0])
        return [CameraConfig("top_view", Pose.create(pose), 256, 256, 1.2, 0.01, 100)]

    # ------------------------------------------------------------------ building
    def _load_agent(self, options: dict):
        with without_render_materials(not self.scene.can_render()):  # no renderer, no Vulkan (.headless)
            super()._load_agent(options, sapien.Pose())

    def _load_scene(self, options: dict):
        with without_render_materials(not self.scene.can_render()):
            self._build_room()

    def _build_room(self) -> None:
        lay = self.layout
        self.ground = build_ground(self.scene, floor_width=20)
        self.ground.set_collision_group_bit(group=2, bit_idx=FETCH_WHEELS_COLLISION_BIT, bit=1)
        self.ground.set_collision_group_bit(group=2, bit_idx=FETCH_BASE_COLLISION_BIT, bit=1)
        for lk in self.agent.robot.links:  # a magically held object (same bit) ignores the robot
            lk.set_collision_group_bit(group=2, bit_idx=HOLD_BIT, bit=1)
        L, W = lay.room
        grey = [0.8, 0.8, 0.8, 1]
        walls = [("wall_n", (0, W / 2 + WALL_T / 2), (L / 2 + WALL_T, WALL_T / 2)),
                 ("wall_s", (0, -W / 2 - WALL_T / 2), (L / 2 + WALL_T, WALL_T / 2)),
                 ("wall_e", (L / 2 + WALL_T / 2, 0), (WALL_T / 2, W / 2)),
                 ("wall_w", (-L / 2 - WALL_T / 2, 0), (WALL_T / 2, W / 2))]
        self.walls = [actors.build_box(self.scene, half_sizes=[hx, hy, WALL_H / 2], color=grey, name=n,
                                       body_type="static", initial_pose=sapien.Pose(p=[cx, cy, WALL_H / 2]))
                      for n, (cx, cy), (hx, hy) in walls]
        self.furniture = {f.name: assets.build_furniture(self.scene, f) for f in lay.furniture}
        self.fridge = assets.build_fridge(self.scene, lay)
        # never let PhysX put the door (or the robot) to sleep: a slowly moving door fell
        # asleep half open, and a new drive target does not wake a sleeping articulation
        self.fridge._objs[0].sleep_threshold = 0.0
        self.agent.robot._objs[0].sleep_threshold = 0.0
        self.fridge_door = self.fridge.active_joints_map["fridge_door_joint"]
        self.fridge_door_link = self.fridge.links_map["fridge_door"]
        self.light_switch = assets.build_light_switch(self.scene, lay)
        self.pickables = {name: assets.build_pickable(self.scene, PICKABLE_KINDS[name], name)
                          for name in self.pickable_names}
        # names of the PhysX entities of each object, for ray casts and contact tests
        self.entity_names = {n: {o._objs[0].name} for n, o in self.pickables.items()}
        self.entity_names[FRIDGE] = {lk._objs[0].entity.name for lk in self.fridge.links}
        self.entity_names[LIGHT_SWITCH] = {self.light_switch._objs[0].name}
        for n, f in self.furniture.items():
            self.entity_names[n] = {f._objs[0].name}
        # the SAPIEN objects behind ManiSkill's wrappers, read and set directly on the hot
        # path (the wrappers build batched torch tensors for every pose)
        self._pickable_entities = {n: o._objs[0] for n, o in self.pickables.items()}
        self._switch_entity = self.light_switch._objs[0]
        self._fridge_px = self.fridge._objs[0]
        self._door_link_px = self.fridge_door_link._objs[0]
        self._door_joint_px = self.fridge_door._objs[0]
        self._tcp_px = self.agent.tcp._objs[0]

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

    # ------------------------------------------------------------------ episodes
    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        rng = self._episode_rng
        lay = self.layout
        j = lay.jitter_position
        self.goal_progress = 0
        start = options.get("start_pose") if options else None  # (x, y, yaw): a test episode's start
        spread = options.get("object_spread") if options else None  # metres: a test episode's placements
        self.release_held()
        placed: dict[str, list[np.ndarray]] = {}
        for name, place in lay.objects.items():
            obj = self.pickables[name]
            if spread is None:
                local = np.asarray(place.offset) + rng.uniform(-j, j, size=2)
            else:
                local = self._spread_place(place, spread, placed.setdefault(place.support, []), rng)
            p = self.support_point(place.support, local)
            obj.set_pose(Pose.create_from_pq(p=[p[0], p[1], p[2] + self.object_half_height(name) + 0.002],
                                             q=self.upright(name)))
            obj.set_linear_velocity(torch.zeros(1, 3))
            obj.set_angular_velocity(torch.zeros(1, 3))
        self.set_door_angle(0.0)
        self.hold_door(0.0)  # the same holding drive that Open/Close leave
        qpos = self.agent.keyframes["rest"].qpos.copy()
        arm_idx = [i for i, jt in enumerate(self.agent.robot.active_joints) if jt.name in self.agent.arm_joint_names]
        qpos[arm_idx] = ARM_TUCK
        if start is None:
            qpos[0] = lay.robot_position[0] + rng.uniform(-j, j)
            qpos[1] = lay.robot_position[1] + rng.uniform(-j, j)
            qpos[2] = lay.robot_yaw + rng.uniform(-lay.jitter_yaw, lay.jitter_yaw)
        else:
            qpos[0], qpos[1], qpos[2] = (float(v) for v in start)
        self.agent.reset(qpos)
        self.agent.robot.set_pose(sapien.Pose())
        self.light_on = False

    def _spread_place(self, place, spread: float, others: list[np.ndarray], rng) -> np.ndarray:
        """A test episode's place of a pickable on its support (local xy from the support's
        centre): its offset +- ``spread`` on each axis (+- ``jitter.position`` on the fridge's
        shelf), kept :data:`PLACE_MARGIN` inside the top and :data:`PLACE_APART` from the
        ``others`` already on this support (up to 20 draws, then the offset itself); the
        chosen place is appended to ``others``."""
        _, half, _ = self.support_frame(place.support)
        s = self.layout.jitter_position if place.support == FRIDGE else spread
        lim = np.maximum(np.asarray(half) - PLACE_MARGIN, 0.0)
        off = np.clip(np.asarray(place.offset, dtype=float), -lim, lim)
        local = off
        for _ in range(20):
            cand = np.clip(off + rng.uniform(-s, s, size=2), -lim, lim)
            if all(np.linalg.norm(cand - o) >= PLACE_APART for o in others):
                local = cand
                break
        others.append(local)
        return local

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

    # ------------------------------------------------------------------ ManiSkill task API
    def subgoal_holds(self, obj: str, status: str, receptacle: str | None = None) -> bool:
        """Whether sub-goal (``obj`` reaches ``status``, onto ``receptacle`` for Put) holds now
        (the predicates of :func:`llftc_bench.env.goals.subgoal_done`, read off the scene)."""
        if status == "PickUp":
            return self.held == obj
        if status == "Put":
            return self.held != obj and self.on_receptacle(obj, receptacle)
        if status in ("Open", "Close"):
            return self.is_open(obj) == (status == "Open")
        return self.is_on(obj) == (status == "ToggleOn")

    def evaluate(self):
        """``success``, ``fail``, ``goal_progress`` and ``light_on`` (module docstring);
        advances ``goal_progress`` past every sub-goal that now holds, in order."""
        while self.goal_progress < len(self.goal) and self.subgoal_holds(*self.goal[self.goal_progress]):
            self.goal_progress += 1
        dropped = any(status in ("PickUp", "Put") and self.held != obj
                      and float(self.pickables[obj].pose.p[0, 2]) < self.object_half_height(obj) + 0.03
                      for obj, status, _ in self.goal)
        success = self.goal_progress == len(self.goal)
        return dict(success=torch.tensor([success]), fail=torch.tensor([dropped and not success]),
                    goal_progress=torch.tensor([self.goal_progress]), light_on=torch.tensor([self.light_on]))

    def _get_obs_extra(self, info: dict):
        return dict(fridge_qpos=self.fridge.qpos, light_on=torch.tensor([[float(self.light_on)]]))

    def compute_dense_reward(self, obs, action, info):
        return info["goal_progress"].to(torch.float32)

    def compute_normalized_dense_reward(self, obs, action, info):
        return self.compute_dense_reward(obs, action, info) / len(self.goal)


def goal_predicates(goal: str | list | dict, names: tuple[str, ...]) -> tuple[tuple[str, str, str | None], ...]:
    """A goal task as ``(object, status, receptacle)`` triples: ``goal`` is a goal-task name
    (``configs/tasks/<name>.json``), a ``.json`` path, or the file's decoded content (one
    sub-goal, a list of them, or ``{"subgoals": [...]}``). Full validation against the object
    catalog is :func:`llftc_bench.env.goals.validate_goal`'s; here only the names are checked."""
    import json
    from pathlib import Path

    from llftc_bench.resources import CONFIG_DIR

    if isinstance(goal, str | Path):
        path = Path(goal) if str(goal).endswith(".json") else CONFIG_DIR / "tasks" / f"{goal}.json"
        if not path.is_file():
            raise ValueError(f"goal={goal!r}: no goal-task file {path}; name one of configs/tasks/*.json")
        goal = json.loads(path.read_text())
    subs = goal["subgoals"] if isinstance(goal, dict) and "subgoals" in goal else goal
    subs = [subs] if isinstance(subs, dict) else list(subs)
    out = []
    for g in subs:
        obj, status, rec = g["object"], g["status"], g.get("receptacle")
        for name in (obj, rec):
            if name is not None and name not in names:
                raise ValueError(f"goal={goal!r}: the scene has no object {name!r}; it has {list(names)}")
        out.append((obj, status, rec))
    if not out:
        raise ValueError(f"goal={goal!r}: expected at least one sub-goal")
    return tuple(out)


def _scene_class(env_id: str, layout_name: str, doc: str) -> type[HouseholdScene]:
    cls = type(f"{layout_name.title().replace('_', '')}Scene", (HouseholdScene,),
               {"layout_name": layout_name, "__doc__": doc, "__module__": __name__})
    return register_env(env_id, max_episode_steps=MAX_EPISODE_STEPS)(cls)


release()  # the placeholders of `import llftc_bench` give way to ManiSkill's registrations
register_env("LLfTC-Household-v0", max_episode_steps=MAX_EPISODE_STEPS)(HouseholdScene)

_SHEET = """Task sheet: {what}

    Randomised by the seed: training episodes: robot start position +-0.05 m and heading
    +-8.6 deg, the apple's and the mug's place on their support +-0.05 m. Test episodes: the
    start anywhere on the reachable lattice (0.25 m) facing one of its four headings, the
    apple's and the mug's place +-0.15 m on their support's top (+-0.05 m in the fridge).
    Layout: ``configs/scenes/{name}.yaml``.
    Default goal task: PickUp apple ({note})."""

KitchenScene = _scene_class("LLfTC-Kitchen-v0", "kitchen", _SHEET.format(
    name="kitchen", note="on the counter, about 2.5 m from the start",
    what="a 5 x 4 m kitchen: counter on the north wall (apple), table in the middle (mug), fridge "
         "in the north-east corner, light switch on the west wall; the robot starts south-west."))
KitchenIslandScene = _scene_class("LLfTC-KitchenIsland-v0", "kitchen_island", _SHEET.format(
    name="kitchen_island", note="on the island's east end",
    what="a 6 x 5 m kitchen: an island in the middle (apple), a counter on the north wall (mug), a "
         "side table south-west, fridge on the west wall, switch on the east wall; the robot starts "
         "south-east facing north."))
DiningScene = _scene_class("LLfTC-Dining-v0", "dining", _SHEET.format(
    name="dining", note="inside the closed fridge: open it first",
    what="a 6 x 4 m dining room: dining table in the middle, sideboard on the south wall (mug), "
         "fridge on the east wall with the apple on its shelf behind the closed door, switch on "
         "the west wall; the robot starts west."))
LivingScene = _scene_class("LLfTC-Living-v0", "living", _SHEET.format(
    name="living", note="on the low coffee table in front of the sofa",
    what="a 5 x 5 m living room: sofa on the north wall, coffee table in front of it (apple), side "
         "table south-east (mug), bookshelf on the west wall, fridge north-east, switch on the "
         "south wall; the robot starts south-west facing north-east."))
StudioScene = _scene_class("LLfTC-Studio-v0", "studio", _SHEET.format(
    name="studio", note="on the desk behind the partition",
    what="a 7 x 3.5 m studio split by a 1.8 m partition wall: the robot starts west, the apple "
         "lies on the desk east of the partition (go round its north end); counter north-west "
         "(mug), fridge on the west wall, switch on the north wall."))

#: scene name -> ManiSkill env id of the shipped scenes
SCENE_IDS = {"kitchen": "LLfTC-Kitchen-v0", "kitchen_island": "LLfTC-KitchenIsland-v0",
             "dining": "LLfTC-Dining-v0", "living": "LLfTC-Living-v0", "studio": "LLfTC-Studio-v0"}
