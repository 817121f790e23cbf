"""One episode contract (llftc_bench.sim.actions.episode): the gymnasium id (VerbWrapper) and the
TorchRL env (LLfTCEnv) give the same terminated, truncated and reward at every step of the
same actions from the same seed, through a goal completion at the last allowed verb, a
dropped goal object, ``Done`` and the action limit; the trainer's episodes are the same
contract with a drop that does not end them (real scenes, CPU PhysX)."""
from __future__ import annotations

import gymnasium as gym
import pytest
import torch

import llftc_bench  # noqa: F401  (registers the scenes)
from llftc_bench.agents.actors import Proposal
from llftc_bench.agents.rollout import run_episode
from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.env.planner import plan_task
from llftc_bench.sim.actions.episode import EpisodeContract, benchmark_contract
from llftc_bench.sim.actions.verbs import VerbWrapper
from llftc_bench.sim.actions.vocabulary import Action

MAKE = dict(obs_mode="state", control_mode="discrete", sim_backend="cpu", render_backend="none")
STEP = -0.01  # the reward of a verb that completes nothing: 0 sub-goals - the step penalty


@pytest.fixture(scope="module")
def plan():
    """The oracle planner's pickup plan for the living room, episode seed 0 (physical navigation)."""
    env = LLfTCEnv("living", "pickup_apple", seed=0)
    try:
        env.reset(seed=0)
        steps = plan_task(env)
        assert env.complete
    finally:
        env.close()
    return [(int(v), max(int(o), 0)) for v, o in steps]


@pytest.fixture(scope="module")
def put_goal():
    """A goal that the pickup plan does not reach: Put the apple on another receptacle than its own."""
    scene = gym.make("LLfTC-Living-v0", **MAKE)
    try:
        u = scene.unwrapped
        table = next(r for r in u.receptacle_names if r != u.layout.objects["apple"].support)
    finally:
        scene.close()
    return [{"object": "apple", "status": "Put", "receptacle": table}]


def gym_episode(actions, contract: EpisodeContract, goal=None) -> list[tuple]:
    """(terminated, truncated, reward, success, fail, action_success) of each verb through the
    gymnasium id, until the episode ends."""
    env = VerbWrapper(gym.make("LLfTC-Living-v0", max_episode_steps=contract.max_actions,
                               **MAKE, **({} if goal is None else {"goal": goal})),
                      end_on_fail=contract.end_on_fail)
    assert env.contract == contract
    try:
        env.reset(seed=0)
        rows = []
        for a in actions:
            _, reward, terminated, truncated, info = env.step(a)
            rows.append((bool(terminated), bool(truncated), round(float(reward[0]), 6), bool(info["success"]),
                         bool(info["fail"]), bool(info["action_success"])))
            if rows[-1][0] or rows[-1][1]:
                break
        return rows
    finally:
        env.close()


def torchrl_episode(env: LLfTCEnv, actions, contract: EpisodeContract) -> list[tuple]:
    """The same rows through ``LLfTCEnv.step`` (TorchRL), the episode reset under ``contract``."""
    td = env.reset(seed=0, contract=contract)
    rows = []
    for verb, obj in actions:
        td.set("action", torch.tensor(verb)).set("object", torch.tensor(obj))
        td = env.step(td)["next"]
        rows.append((bool(td["terminated"]), bool(td["truncated"]), round(float(td["reward"]), 6),
                     bool(td["success"]), bool(td["fail"]), bool(td["action_success"])))
        assert bool(td["done"]) == (rows[-1][0] or rows[-1][1])
        if rows[-1][0] or rows[-1][1]:
            break
    return rows


class Script:
    """An actor that proposes the given actions in turn (what run_episode's loop sees)."""

    def __init__(self, actions):
        self.actions = list(actions)

    def reset(self, env) -> None:
        self.left = iter(self.actions)

    def propose(self, env, last_success: bool) -> Proposal:
        verb, obj = next(self.left)
        return Proposal(Action(verb), obj, "script")


def test_goal_reached_with_the_last_allowed_verb_is_terminated_not_truncated(plan):
    n = len(plan)
    contract = EpisodeContract(max_actions=n)
    # by hand: n - 1 verbs that complete nothing, then the pickup completes the one sub-goal
    want = [(False, False, STEP, False, False, True)] * (n - 1) + [(True, False, 0.99, True, False, True)]
    assert gym_episode(plan, contract) == want
    env = LLfTCEnv("living", "pickup_apple", max_actions=n, seed=0)
    try:
        assert env.contract == contract
        assert torchrl_episode(env, plan, contract) == want
        res = run_episode(env, Script(plan), seed=0, max_actions=n, feature_set="default", fast=True)
        assert res.success and res.actions == n and res.failed_actions == 0
    finally:
        env.close()


def test_a_dropped_goal_object_ends_the_episode_in_both_apis_and_not_the_benchmarks(plan, put_goal):
    actions = plan + [(int(Action.DropHandObject), 0)] + [(int(Action.LookUp), 0), (int(Action.LookDown), 0)] * 2
    contract = EpisodeContract(max_actions=len(actions))
    rows = gym_episode(actions, contract, put_goal)
    # holding the apple after the plan, the Put sub-goal not reached: no reward but the step penalty
    assert rows[:len(plan)] == [(False, False, STEP, False, False, True)] * len(plan)
    # the apple lands on the floor during the drop or the head moves after it: that verb ends the episode
    assert len(plan) < len(rows) < len(actions)
    assert rows[-1] == (True, False, STEP, False, True, True)
    assert not any(r[0] or r[4] for r in rows[:-1])
    env = LLfTCEnv("living", put_goal, max_actions=len(actions), seed=0)
    try:
        assert torchrl_episode(env, actions, contract) == rows
        # end_on_fail off (the benchmark's option): the same verbs, the episode goes on to the budget
        kept = EpisodeContract(max_actions=len(actions), end_on_fail=False)
        assert kept == benchmark_contract(len(actions))
        longer = gym_episode(actions, kept, put_goal)
        assert torchrl_episode(env, actions, kept) == longer
        k = len(rows)
        assert longer[:k - 1] == rows[:k - 1] and len(longer) == len(actions)
        assert [r[4] for r in longer[k - 1:]] == [True] * (len(actions) - k + 1)  # failed from the drop on
        assert [r[:3] for r in longer[k - 1:]] == [(False, False, STEP)] * (len(actions) - k) + [(False, True, STEP)]
        res = run_episode(env, Script(actions), seed=0, max_actions=len(actions), feature_set="default", fast=True)
        assert not res.success and res.actions == len(actions) and env.outcome.fail and env.outcome.truncated
    finally:
        env.close()


def test_done_ends_and_the_action_limit_truncates_in_both_apis():
    turn, done = (int(Action.RotateLeft), 0), (int(Action.Done), 0)
    contract = EpisodeContract(max_actions=3)
    # Done: terminated, not a success, the step penalty
    want_done = [(False, False, STEP, False, False, True), (True, False, STEP, False, False, True)]
    # three turns with a budget of 3: truncated at the third, never terminated
    want_limit = [(False, False, STEP, False, False, True)] * 2 + [(False, True, STEP, False, False, True)]
    assert gym_episode([turn, done], contract) == want_done
    assert gym_episode([turn] * 4, contract) == want_limit
    env = LLfTCEnv("living", "pickup_apple", navigation="physical", max_actions=3, seed=0)
    try:
        assert torchrl_episode(env, [turn, done], contract) == want_done
        assert torchrl_episode(env, [turn] * 4, contract) == want_limit
    finally:
        env.close()


def test_bad_contracts_are_refused_with_the_fix():
    with pytest.raises(ValueError, match=r"max_actions=0: expected a positive whole number"):
        EpisodeContract(max_actions=0)
    with pytest.raises(ValueError, match=r"end_on_fail='no': expected True"):
        EpisodeContract(end_on_fail="no")
    with pytest.raises(ValueError, match=r"max_actions=0"):
        LLfTCEnv("living", max_actions=0)
