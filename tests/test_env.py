"""The five scenes, the discrete actions and LLfTCEnv, on the real ManiSkill scenes."""
from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.env.planner import plan_task
from llftc_bench.sim.actions.vocabulary import Action
from llftc_bench.sim.scene.ids import SCENE_IDS

SCENES = tuple(SCENE_IDS)

# Found by llftc_bench.env.planner.plan_task (teleport search) for episode seed 0; written
# out so that they test the scenes independently of the planner.
PLANS = {
    "kitchen": "MoveAhead MoveAhead MoveAhead MoveAhead RotateLeft MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead "
               "MoveAhead MoveAhead MoveAhead MoveRight MoveAhead PickupObject:apple",
    "kitchen_island": "MoveAhead MoveAhead MoveAhead MoveAhead MoveLeft MoveLeft MoveLeft MoveLeft PickupObject:apple",
    "dining": "MoveAhead MoveAhead MoveAhead MoveRight MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead "
              "MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead OpenObject:fridge MoveAhead PickupObject:apple",
    "living": "MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead PickupObject:apple",
    "studio": "MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveLeft MoveLeft MoveLeft MoveLeft MoveLeft "
              "MoveLeft MoveLeft MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead MoveAhead "
              "MoveRight MoveRight MoveRight MoveRight MoveRight MoveRight MoveRight MoveRight PickupObject:apple",
}


def parse_plan(env: LLfTCEnv, text: str) -> list[tuple[Action, int]]:
    out = []
    for tok in text.split():
        verb, _, obj = tok.partition(":")
        out.append((Action[verb], env.object_names.index(obj) if obj else -1))
    return out


@pytest.mark.parametrize("scene", SCENES)
def test_scene_builds_and_resets_with_jitter(env_cache, scene):
    env = env_cache(scene)
    td = env.reset(seed=0)
    lay = env.layout
    x, y, _ = td["agent_pos"].tolist()
    assert abs(x - lay.robot_position[0]) <= lay.jitter_position + 1e-3
    assert abs(y - lay.robot_position[1]) <= lay.jitter_position + 1e-3
    assert env.object_names[:4] == ("apple", "mug", "fridge", "light_switch")
    assert td["object_pos"].shape == (len(env.object_names), 3)
    assert not td["success"].item() and not td["held"].any()
    # objects rest on their support, placed within the jitter of their offset
    apple = td["object_pos"][0].numpy()
    support = lay.objects["apple"].support
    assert env.sim_env.on_receptacle("apple", support)
    expect = env.sim_env.support_point(support, lay.objects["apple"].offset)
    assert np.all(np.abs(apple[:2] - expect[:2]) <= lay.jitter_position + 1e-3)
    # another seed moves the robot and the apple
    td2 = env.reset(seed=1)
    assert not torch.equal(td["agent_pos"], td2["agent_pos"])
    assert not torch.equal(td["object_pos"][0], td2["object_pos"][0])


@pytest.mark.parametrize("navigation", ["teleport", "physical"])
@pytest.mark.parametrize("scene", SCENES)
def test_scripted_plan_picks_up_the_apple(env_cache, scene, navigation):
    env = env_cache(scene, navigation)
    env.reset(seed=0)
    plan = parse_plan(env, PLANS[scene])
    for i, (verb, obj) in enumerate(plan):
        assert not env.complete, f"complete early at step {i}"
        result, _ = env.step_action(verb, obj)
        assert result.success, f"step {i} {verb.name}: {result.reason}"
    assert env.complete
    apple = env.object_names.index("apple")
    assert env.state["held"][apple].item()
    # the held apple rides with the gripper
    tcp = env.sim_env.agent.tcp.pose.p[0].numpy()
    assert np.linalg.norm(env.state["object_pos"][apple].numpy() - tcp) < 0.05


@pytest.mark.parametrize("navigation", ["teleport", "physical"])
def test_move_into_wall_fails_and_leaves_pose(env_cache, navigation):
    env = env_cache("kitchen", navigation)
    env.reset(seed=0)
    # face south (start heading ~0 rad, RotateRight = -90 deg) and drive to the wall at y = -2
    assert env.step_action(Action.RotateRight)[0].success
    for _ in range(10):
        before = env.executor.drive.base_pose()
        state_before = env.state.clone()
        result, _ = env.step_action(Action.MoveAhead)
        if not result.success:
            break
    else:
        pytest.fail("never reached the wall")
    assert result.reason == "blocked by wall_s"
    after = env.executor.drive.base_pose()
    assert np.allclose(before, after, atol=2e-3), (before, after)
    assert torch.allclose(env.state["agent_pos"], state_before["agent_pos"], atol=2e-3)
    assert after[1] - (-2.0) < 0.6  # it really is at the south wall


def test_impossible_actions_report_why_and_change_nothing(env_cache):
    env = env_cache("kitchen", "teleport")
    env.reset(seed=0)
    names = env.object_names
    snap_pos = env.state["object_pos"].clone()
    cases = [
        ((Action.PickupObject, names.index("apple")), "apple is not visible"),
        ((Action.PickupObject, names.index("fridge")), "fridge cannot be picked up"),
        ((Action.PutObject, names.index("table")), "the hand is empty"),
        ((Action.DropHandObject, -1), "the hand is empty"),
        ((Action.ToggleObjectOff, names.index("light_switch")), "the light is already off"),
        ((Action.CloseObject, names.index("fridge")), "the fridge is already closed"),
        ((Action.OpenObject, names.index("mug")), "mug cannot be opened"),
        ((Action.PickupObject, 99), "needs an object index in [0, 6), got 99"),
    ]
    for (verb, obj), reason in cases:
        result, _ = env.step_action(verb, obj)
        assert not result.success and reason in result.reason, (verb, result.reason)
    assert torch.allclose(env.state["object_pos"], snap_pos, atol=1e-4)
    for _ in range(8):  # the head tilt stops at its limit
        result, _ = env.step_action(Action.LookUp)
    assert not result.success and result.reason == "head tilt at its limit"


def test_check_env_specs_and_rollout(env_cache):
    env = env_cache("living", "teleport")
    check_env_specs(env)
    torch.manual_seed(0)
    ro = env.rollout(30, break_when_any_done=False)
    assert ro.batch_size == torch.Size([30])
    assert ro["next", "reward"].shape == (30, 1)
    failed = ~ro["next", "action_success"].squeeze(-1)
    reasons = ro["next", "reason"]
    assert all(reasons[i] != "" for i in range(30) if failed[i])
    assert all(reasons[i] == "" for i in range(30) if not failed[i])


def test_episode_ends_at_max_actions_and_on_done():
    env = LLfTCEnv("living", navigation="teleport", max_actions=3)
    try:
        env.reset(seed=0)
        action = {"action": torch.tensor(int(Action.RotateLeft)), "object": torch.tensor(0)}
        for _ in range(3):
            nxt = env.step(env.full_action_spec.zero().update(action))["next"]
        assert nxt["truncated"].item() and nxt["done"].item() and not nxt["terminated"].item()
        env.reset(seed=0)
        out = env.step(env.full_action_spec.zero().update({"action": torch.tensor(int(Action.Done))}))
        assert out["next", "terminated"].item() and not out["next", "success"].item()
    finally:
        env.close()


def _trajectory(seed: int, navigation: str) -> list[torch.Tensor]:
    env = LLfTCEnv("kitchen", navigation=navigation, seed=seed)
    try:
        env.set_seed(seed)
        torch.manual_seed(seed)
        ro = env.rollout(25, break_when_any_done=False)
        return [ro["next", "agent_pos"], ro["next", "object_pos"], ro["next", "heading"], ro["action"]]
    finally:
        env.close()


def test_same_seed_same_trajectory():
    a, b = _trajectory(3, "physical"), _trajectory(3, "physical")
    for x, y in zip(a, b, strict=True):
        assert torch.equal(x, y)
    c = _trajectory(4, "physical")
    assert not torch.equal(a[0], c[0])


def test_gymnasium_make_runs_each_scene():
    for scene, env_id in SCENE_IDS.items():
        env = gym.make(env_id, obs_mode="state", control_mode="discrete", sim_backend="cpu", render_backend="none")
        try:
            obs, _ = env.reset(seed=0)
            obs2, *_ = env.step(env.action_space.sample())
            assert obs.shape == obs2.shape and torch.isfinite(obs2).all(), scene
        finally:
            env.close()


def test_sixth_scene_from_a_file(tmp_path):
    text = (
        "name: hallway\nroom: [4.0, 3.0]\n"
        "furniture:\n  - {name: bench, kind: table, center: [1.0, 0.9], half_size: [0.4, 0.3], height: 0.7}\n"
        "fridge: {center: [-1.65, 1.0], yaw: 0}\nlight_switch: {position: [2.0, -1.0], yaw: 180}\n"
        "objects:\n  apple: {support: bench, offset: [0.0, 0.0]}\n"
        "robot: {position: [0.0, -0.8], yaw: 90}\n")
    path = tmp_path / "hallway.yaml"
    path.write_text(text)
    env = LLfTCEnv(str(path), "pickup_apple", navigation="teleport")
    try:
        env.reset(seed=0)
        assert env.object_names == ("apple", "fridge", "light_switch", "bench")
        plan = plan_task(env)
        assert env.complete and plan[-1][0] is Action.PickupObject
    finally:
        env.close()


def test_multi_step_task_open_pick_put(env_cache):
    env = env_cache("dining", "teleport", task="fridge_apple_to_table")
    env.reset(seed=0)
    plan = plan_task(env)
    verbs = [v for v, _ in plan if v not in (Action.MoveAhead, Action.MoveBack, Action.MoveLeft, Action.MoveRight,
                                              Action.RotateLeft, Action.RotateRight)]
    assert verbs == [Action.OpenObject, Action.PickupObject, Action.PutObject]
    assert env.complete
    assert env.sim_env.on_receptacle("apple", "dining_table") and env.sim_env.held is None
    assert env.state["is_open"][env.object_names.index("fridge")].item()


def test_toggle_light_switch(env_cache):
    env = env_cache("living", "teleport", task="light_on")
    env.reset(seed=0)
    plan_task(env)
    assert env.complete and env.sim_env.light_on
    assert env.state["is_on"][env.object_names.index("light_switch")].item()


def test_physical_grasp_picks_the_mug_from_the_table():
    env = LLfTCEnv("kitchen", "pickup_mug", navigation="teleport", grasp="physical")
    try:
        env.reset(seed=0)
        plan = plan_task(env)
        assert env.complete, plan
        mug = env.sim_env.pickables["mug"]
        assert env.sim_env.agent.is_grasping(mug).item()
        assert float(mug.pose.p[0, 2]) > 0.75 + 0.05 + 0.05  # lifted off the table top
        assert env.sim_env.held == "mug" and not env.sim_env.held_magic
    finally:
        env.close()


def test_snapshot_restore_is_exact(env_cache):
    env = env_cache("kitchen", "physical")
    env.reset(seed=0)
    for a in (Action.MoveAhead, Action.RotateLeft):
        env.step_action(a)
    snap = env.snapshot()
    first = [env.step_action(a)[0] for a in (Action.MoveAhead, Action.MoveAhead)]
    s1 = env.state.clone()
    env.restore(snap)
    second = [env.step_action(a)[0] for a in (Action.MoveAhead, Action.MoveAhead)]
    assert first == second
    assert torch.allclose(env.state["agent_pos"], s1["agent_pos"], atol=1e-5)
    assert math.isclose(env.executor.nominal[0], snap.executor.nominal[0] + 0.0, abs_tol=1.0)


def test_physx_state_is_maniskills_state_dict_bit_for_bit(env_cache):
    """PhysxState reads what ManiSkill's get_state_dict reads and writes what its
    set_state_dict writes, with the magically held apple (kinematic) and the door open."""
    env = env_cache("dining", "teleport", task="open_fridge")
    env.reset(seed=3)
    for verb, obj in plan_task(env):
        env.step_action(verb, obj)
    sim = env.sim_env
    ps = env.executor.undo.physx_state
    ref = sim.get_state_dict()
    mine = ps.capture()
    ref_rows = [v[0].numpy() for v in ref["actors"].values()] + [v[0].numpy() for v in ref["articulations"].values()]
    my_rows = [np.concatenate(a) for a in (*mine[0], *mine[1])]
    assert [r.dtype for r in my_rows] == [np.float32] * len(ref_rows)
    assert all(np.array_equal(a, b) for a, b in zip(ref_rows, my_rows, strict=True))

    def physics() -> np.ndarray:
        rows = [np.concatenate([e.pose.p, e.pose.q]) for e in sim.scene.sub_scenes[0].entities]
        rows += [art._objs[0].qpos for art in (sim.agent.robot, sim.fridge)]
        rows += [art._objs[0].qvel for art in (sim.agent.robot, sim.fridge)]
        return np.concatenate(rows)

    env.step_action(Action.MoveBack)
    sim.set_state_dict(ref)
    by_maniskill = physics()
    env.step_action(Action.MoveBack)
    ps.apply(mine)
    assert np.array_equal(physics(), by_maniskill)


def test_a_scene_without_renderer_starts_no_vulkan():
    """Neither the simulation device nor the visuals' materials start SAPIEN's renderer
    (its software Vulkan driver maps LLVM: about 130 MB); the patched names are back after.
    In a fresh process: another test here may have rendered (videos)."""
    code = textwrap.dedent("""
        import sapien, sapien.wrapper.urdf_loader as urdf_loader
        import mani_skill.envs.sapien_env as sapien_env
        from mani_skill.envs.utils.system.backend import parse_sim_and_render_backend
        from llftc_bench.env.llftc_env import LLfTCEnv
        env = LLfTCEnv("kitchen", navigation="teleport", seed=0)
        maps = open("/proc/self/maps").read()
        assert "libLLVM" not in maps and "libvulkan_lvp" not in maps, "a renderer was started"
        assert urdf_loader.RenderMaterial is sapien.pysapien.render.RenderMaterial
        assert sapien.render.RenderMaterial is sapien.pysapien.render.RenderMaterial
        assert sapien_env.parse_sim_and_render_backend is parse_sim_and_render_backend
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-2000:]


def test_using_switches_backends_and_restores_them_also_on_error(env_cache):
    env = env_cache("kitchen", "physical")
    ex = env.executor
    nav, grasp = ex.navigation, ex.grasp
    assert (nav.name, grasp.name) == ("physical", "magic")
    with env.using(navigation="teleport", grasp="physical"):
        assert (ex.navigation.name, ex.grasp.name) == ("teleport", "physical")
        with env.using(grasp="magic"):  # None keeps the other backend
            assert (ex.navigation.name, ex.grasp.name) == ("teleport", "magic")
        assert ex.grasp.name == "physical"
    assert ex.navigation is nav and ex.grasp is grasp
    with pytest.raises(RuntimeError, match="boom"):
        with env.using(navigation="teleport"):
            raise RuntimeError("boom")
    assert ex.navigation is nav
    with pytest.raises(ValueError, match=r"navigation='fly': expected one of \['physical', 'teleport'\]"):
        with env.using(navigation="fly"):
            pass
    assert ex.navigation is nav


def test_planner_searches_with_teleport_and_gives_the_backend_back(env_cache, monkeypatch):
    env = env_cache("living", "physical")
    env.reset(seed=0)
    seen = []
    step = env.step_action

    def spy(verb, obj=-1):
        seen.append(env.executor.navigation.name)
        return step(verb, obj)

    monkeypatch.setattr(env, "step_action", spy)
    plan = plan_task(env)
    assert env.complete and plan[-1][0] is Action.PickupObject
    assert "teleport" in seen and seen[-1] == "physical"  # searched with teleport, replayed with physical
    assert env.executor.navigation.name == "physical"
    env.reset(seed=0)
    calls = []

    def fail_in_search(verb, obj=-1):
        calls.append(verb)
        if len(calls) == 3:
            raise RuntimeError("simulator died")
        return step(verb, obj)

    monkeypatch.setattr(env, "step_action", fail_in_search)
    with pytest.raises(RuntimeError, match="simulator died"):
        plan_task(env)
    assert env.executor.navigation.name == "physical"
