"""Household scenes for Fetch, built from primitives (no downloaded assets).

``HouseholdScene`` is a ManiSkill ``BaseEnv`` that builds a room from a
:class:`~llftc_bench.sim.scene.layout.SceneLayout`: a floor, four walls, the furniture, the
layout's pickable objects, the fridge and the light switch (a static plate with a
logical on/off state), from the primitives of :mod:`.assets`; what each object can do is
in :mod:`.catalog` (``HouseholdScene.objects``). It runs with
``sim_backend="cpu"``, ``render_backend="none"`` (or ``"cpu"`` for camera images).

The five shipped scenes are subclasses registered as ``LLfTC-<Scene>-v0``; any scene
file runs as ``gym.make("LLfTC-Household-v0", layout="path/to/scene.yaml")``.

ManiSkill's task API: the scene is given its goal task (``goal=``: a
:class:`~llftc_bench.sim.goals.GoalTask`, a goal-task name such as ``"pickup_apple"``, a JSON
path, or the JSON's decoded content; default the scene file's ``task``), validated against
the scene. :meth:`HouseholdScene.evaluate` reads the scene and reports ``success`` (every
sub-goal reached, in order), ``fail`` (a pickable object of the goal task lies on the floor
before success: dropped, nothing can reach it again), ``subgoal_index`` (sub-goals reached)
and ``light_on``, so gymnasium's ``info["success"]`` works; the progress is kept by
:meth:`HouseholdScene.record_progress`, once per verb (both from :mod:`llftc_bench.sim.goals`).
``max_episode_steps`` is :data:`~llftc_bench.sim.scene.ids.MAX_EPISODE_STEPS` = 200, the
paper's verb budget: one episode step is one verb of the vocabulary, executed by
:class:`~llftc_bench.sim.actions.verbs.VerbWrapper`, whose reward, termination and truncation are the
episode contract's (:mod:`llftc_bench.sim.actions.episode`). ManiSkill's own ``step`` drives the robot's joints for
one control step and is not how the benchmark acts; its dense reward is ``subgoal_index``
(normalised: divided by the number of sub-goals), a state value ManiSkill's API asks for.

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

import gymnasium
import numpy as np
import sapien
import torch
from mani_skill.agents.robots.fetch import FETCH_BASE_COLLISION_BIT, FETCH_WHEELS_COLLISION_BIT
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils.building import actors
from mani_skill.utils.building.ground import build_ground
from mani_skill.utils.registration import REGISTERED_ENVS, register_env
from mani_skill.utils.structs import Pose
from mani_skill.utils.structs.types import SimConfig

from llftc_bench.sim.goals import GoalTask, advance, dropped, goal_task, validate_goal
from llftc_bench.sim.robot.fetch import ARM_TUCK, LLfTCFetch
from llftc_bench.sim.scene import assets
from llftc_bench.sim.scene.assets import WALL_H, WALL_T
from llftc_bench.sim.scene.catalog import FRIDGE, LIGHT_SWITCH, PICKABLE_KINDS, SceneObjects
from llftc_bench.sim.scene.headless import cpu_scene_without_renderer, without_render_materials
from llftc_bench.sim.scene.ids import HOUSEHOLD_ID, MAX_EPISODE_STEPS, SCENE_IDS
from llftc_bench.sim.scene.layout import SceneLayout, load_layout, scene_objects
from llftc_bench.sim.scene.props import HOLD_BIT, SceneProps

#: metres a test episode's pickable stays inside its support's top edge, and apart from another on it
PLACE_MARGIN = 0.08
PLACE_APART = 0.15


class HouseholdScene(SceneProps, BaseEnv):
    """A household room from a layout file, with the Fetch robot (``llftc_fetch``).

    Objects (``object_names``, the index of every per-object state entry): the pickable
    objects of the layout, ``fridge``, ``light_switch``, then the furniture in file order.
    What the objects are and do once built (supports, the door, the switch, holding) is in
    its base :class:`~llftc_bench.sim.scene.props.SceneProps`.
    """

    SUPPORTED_ROBOTS = ["llftc_fetch"]
    agent: LLfTCFetch
    layout_name: str | None = None  # set by the registered subclasses

    def __init__(self, *args, layout: str | SceneLayout | None = None, robot_uids="llftc_fetch",
                 camera_size: int = 128, goal: GoalTask | str | list | dict | None = None, **kwargs):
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
        #: the goal task evaluate() checks (:mod:`llftc_bench.sim.goals`), validated against the scene
        self.goal: GoalTask = goal_task(goal if goal is not None else lay.default_goal)
        validate_goal(self.goal, lay.name, self.objects)
        #: sub-goals reached so far in this episode (:meth:`record_progress`)
        self.subgoal_index = 0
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

    # ------------------------------------------------------------------ episodes
    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        rng = self._episode_rng
        lay = self.layout
        j = lay.jitter_position
        self.subgoal_index = 0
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

    # ------------------------------------------------------------------ ManiSkill task API
    def record_progress(self) -> int:
        """Advance :attr:`subgoal_index` past every sub-goal that now holds, in order
        (:func:`~llftc_bench.sim.goals.advance`), and return it. Called once after each verb
        (:class:`~llftc_bench.sim.actions.verbs.VerbWrapper`, :class:`~llftc_bench.env.llftc_env.LLfTCEnv`),
        the one place the progress changes; :meth:`evaluate` only reads."""
        self.subgoal_index = advance(self.goal, self.subgoal_index, self)
        return self.subgoal_index

    def evaluate(self):
        """``success``, ``fail``, ``subgoal_index`` and ``light_on`` of the scene as it is
        (module docstring); reads the scene and changes nothing, as ManiSkill's ``evaluate``."""
        index = advance(self.goal, self.subgoal_index, self)
        success = index == len(self.goal.subgoals)
        fail = not success and dropped(self.goal, self)
        return dict(success=torch.tensor([success]), fail=torch.tensor([fail]),
                    subgoal_index=torch.tensor([index]), light_on=torch.tensor([self.light_on]))

    def _get_obs_extra(self, info: dict):
        return dict(fridge_qpos=self.fridge.qpos, light_on=torch.tensor([[float(self.light_on)]]))

    def compute_dense_reward(self, obs, action, info):
        return info["subgoal_index"].to(torch.float32)

    def compute_normalized_dense_reward(self, obs, action, info):
        return self.compute_dense_reward(obs, action, info) / len(self.goal.subgoals)


def _scene_class(env_id: str, layout_name: str, doc: str) -> type[HouseholdScene]:
    cls = type(f"{layout_name.title().replace('_', '')}Scene", (HouseholdScene,),
               {"layout_name": layout_name, "__doc__": doc, "__module__": __name__})
    return register_env(env_id, max_episode_steps=MAX_EPISODE_STEPS)(cls)


def _release_placeholders() -> None:
    """Remove from gymnasium's registry every scene id that ManiSkill has not registered: the
    placeholders of :func:`llftc_bench.sim.scene.registration.register`, which give way to
    ManiSkill's registrations below (told apart by ``REGISTERED_ENVS``, so that this module
    imports nothing of registration, which imports it)."""
    registry = gymnasium.envs.registration.registry
    for env_id in (HOUSEHOLD_ID, *SCENE_IDS.values()):
        if env_id in registry and env_id not in REGISTERED_ENVS:
            del registry[env_id]


_release_placeholders()
register_env(HOUSEHOLD_ID, max_episode_steps=MAX_EPISODE_STEPS)(HouseholdScene)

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

