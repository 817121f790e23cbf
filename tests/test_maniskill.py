"""The household scenes as ManiSkill tasks: success/fail, the verb budget, verb episodes
through gymnasium and ManiSkill's RecordEpisode (real scenes, CPU PhysX)."""
from __future__ import annotations

import json

import gymnasium as gym
import h5py
import numpy as np
import pytest
from mani_skill.utils.wrappers.record import RecordEpisode

import llftc_bench  # noqa: F401  (registers the scenes)
from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.env.planner import plan_task
from llftc_bench.sim.actions.verbs import VerbWrapper
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS, Action
from llftc_bench.sim.goals import GoalError, Status, SubGoal

MAKE = dict(obs_mode="state", control_mode="discrete", sim_backend="cpu", render_backend="none")


@pytest.fixture(scope="module")
def living_plan():
    """The oracle planner's pickup plan for the living room, episode seed 0 (physical navigation)."""
    env = LLfTCEnv("living", "pickup_apple", seed=0)
    env.reset(seed=0)
    plan = plan_task(env)
    assert env.complete
    env.close()
    return plan


def test_registered_with_the_verb_budget():
    assert gym.spec("LLfTC-Kitchen-v0").max_episode_steps == 200
    env = VerbWrapper(gym.make("LLfTC-Kitchen-v0", **MAKE))
    assert env.max_episode_steps == 200
    assert tuple(env.action_space.nvec) == (NUM_ACTIONS, len(env.unwrapped.object_names))
    env.close()


def test_verb_episode_reports_success_at_the_end(living_plan):
    env = VerbWrapper(gym.make("LLfTC-Living-v0", **MAKE))
    obs, info = env.reset(seed=0)
    assert not bool(info["success"]) and not bool(info["fail"])
    rewards, successes = [], []
    for verb, obj in living_plan:
        obs, reward, terminated, truncated, info = env.step((int(verb), max(obj, 0)))
        assert bool(info["action_success"]), (verb, info["reason"])
        rewards.append(float(reward[0]))
        successes.append(bool(info["success"]))
    assert successes == [False] * (len(living_plan) - 1) + [True]
    # the episode contract's reward: sub-goals completed by the verb - 0.01
    assert rewards == pytest.approx([-0.01] * (len(living_plan) - 1) + [0.99], abs=1e-6)
    assert bool(terminated) and not bool(truncated) and int(info["elapsed_steps"]) == len(living_plan)
    env.close()


def test_dropping_the_goal_object_is_a_fail(living_plan):
    scene_env = gym.make("LLfTC-Living-v0", **MAKE)
    scene = scene_env.unwrapped
    # a goal that picking the apple up does not reach: Put it on another receptacle than its own
    table = next(r for r in scene.receptacle_names if r != scene.layout.objects["apple"].support)
    scene_env.close()
    env = VerbWrapper(gym.make("LLfTC-Living-v0", goal=[{"object": "apple", "status": "Put", "receptacle": table}],
                               **MAKE))
    env.reset(seed=0)
    for verb, obj in living_plan:  # ends holding the apple: Put is not done
        _, _, terminated, _, info = env.step((int(verb), max(obj, 0)))
    assert not bool(info["success"]) and not bool(info["fail"]) and not bool(terminated)
    env.step((int(Action.DropHandObject), 0))  # from about 1.1 m: it lands during the next verbs
    fails = []
    for verb in (Action.LookUp, Action.LookDown, Action.LookUp):
        _, _, terminated, _, info = env.step((int(verb), 0))
        fails.append(bool(info["fail"]))
        if fails[-1]:
            break
    assert fails[-1] and not bool(info["success"]) and bool(terminated), fails
    assert float(env.unwrapped.pickables["apple"].pose.p[0, 2]) < 0.1  # on the floor
    env.close()


def test_record_episode_records_one_step_per_verb(tmp_path, living_plan):
    env = RecordEpisode(VerbWrapper(gym.make("LLfTC-Living-v0", **MAKE)), str(tmp_path), save_video=False,
                        trajectory_name="verbs", record_env_state=False)
    env.reset(seed=0)
    for verb, obj in living_plan:
        env.step(np.array([int(verb), max(obj, 0)]))
    env.close()
    meta = json.loads((tmp_path / "verbs.json").read_text())
    assert [e["elapsed_steps"] for e in meta["episodes"]] == [len(living_plan)]
    assert meta["episodes"][0]["success"] is True
    with h5py.File(tmp_path / "verbs.h5") as f:
        traj = f["traj_0"]
        actions = traj["actions"][()]
        assert actions.shape == (len(living_plan), 2)
        assert [tuple(a) for a in actions] == [(int(v), max(o, 0)) for v, o in living_plan]
        assert traj["success"][()].tolist() == [False] * (len(living_plan) - 1) + [True]


def test_goal_kwarg_is_parsed_and_checked_against_the_scene():
    scene_env = gym.make("LLfTC-Dining-v0", goal="fridge_apple_to_table", **MAKE)
    assert scene_env.unwrapped.goal.subgoals == (
        SubGoal("fridge", Status.Open), SubGoal("apple", Status.PickUp),
        SubGoal("apple", Status.Put, "dining_table"))
    scene_env.close()
    with pytest.raises(GoalError, match="no object 'banana'"):
        gym.make("LLfTC-Dining-v0", goal={"object": "banana", "status": "PickUp"}, **MAKE)
    with pytest.raises(GoalError, match="does not exist"):
        gym.make("LLfTC-Dining-v0", goal="no_such_task", **MAKE)


def test_evaluate_reads_and_record_progress_advances_in_order():
    """Dining, Open(fridge) then PickUp(apple) then Put(apple -> dining_table): the door set
    open by hand makes evaluate() report sub-goal 1 while the kept index stays 0, until
    record_progress(); a later sub-goal that holds first does not count."""
    scene_env = gym.make("LLfTC-Dining-v0", goal="fridge_apple_to_table", **MAKE)
    scene = scene_env.unwrapped
    scene_env.reset(seed=0)
    assert scene.subgoal_index == 0 and int(scene.evaluate()["subgoal_index"]) == 0
    scene.hold("apple")  # sub-goal 2 holds before sub-goal 1: still 0
    assert int(scene.evaluate()["subgoal_index"]) == 0 and scene.record_progress() == 0
    scene.release_held()
    scene.set_door_angle(1.2)
    assert [int(scene.evaluate()["subgoal_index"]) for _ in range(2)] == [1, 1] and scene.subgoal_index == 0
    assert scene.record_progress() == 1 and scene.subgoal_index == 1
    scene.hold("apple")
    assert scene.record_progress() == 2 and not bool(scene.evaluate()["success"])
    scene_env.reset(seed=0)
    assert scene.subgoal_index == 0
    scene_env.close()
