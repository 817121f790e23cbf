"""One episode of acting in an :class:`~llftc_bench.env.llftc_env.LLfTCEnv`.

An *actor* proposes the next action; :func:`run_episode` executes it, keeps the
executed (state, action, B) pairs and counts what happened. Actors:

- :class:`ExploreActor` (training, paper section 3.4): pi's action; "if the action cannot
  be executed ... discard the action and pick a new action according to pi".
- :class:`LLfTCActor` (test, Eq. 4): candidates from pi and pi_theta, each simulated from
  a saved simulator state; the executed one is a candidate that completes the sub-goal if
  any (the paper's "take the action that is successful"), else the lowest B. Eq. 4's
  argmin alone would prefer a progress move (B < 0) over the goal action (B = 0).
- :class:`GreedyActor` (test): pi_theta alone, its best verb that has not just failed.
- :class:`PiActor` (test): pi alone (the paper's "RRT" column).
- :class:`RandomActor` (test): uniformly random valid verbs (the floor).

Every attempted action counts toward ``max_actions`` and failed ones are also counted
apart (the paper's Table 3 "fails").
"""
from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from tensordict import TensorDict

from llftc_bench.env.llftc_env import EnvSnapshot, LLfTCEnv
from llftc_bench.env.tasks import SubGoal
from llftc_bench.llftc.features import features
from llftc_bench.llftc.initial_policy import applicable_verbs
from llftc_bench.llftc.optimality import optimality
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.sim.executor import ActionResult
from llftc_bench.sim.vocabulary import NUM_ACTIONS, TAKES_OBJECT, Action


@dataclass
class Proposal:
    verb: Action
    obj: int
    by: str  # which policy proposed it


@dataclass
class EpisodeResult:
    success: bool
    actions: int
    failed_actions: int
    chosen_by: dict[str, int]
    wall_time: float
    pairs: list[tuple] = field(default_factory=list)  # (features, verb, obj, B, pose key) of executed actions
    reason: str = ""  # why the episode ended without success


def object_for(verb: Action, env: LLfTCEnv) -> int:
    """The object argument pi_theta's verb is applied to: the sub-goal's target for the
    sub-goal's verb; else the first reachable object the verb applies to; else -1 for
    verbs without an object (or the target, which then fails)."""
    if verb not in TAKES_OBJECT:
        return -1
    goal = env.subgoal
    target = env.object_names.index(goal.target)
    if verb is goal.verb:
        return target
    for i in np.flatnonzero(env.state["reachable"].numpy()):
        if verb in applicable_verbs(env.state, int(i)):
            return int(i)
    return target


def pose_key(state: TensorDict) -> tuple:
    """Where the robot is, as a hashable key: position (5 cm), heading (5 degrees), held object."""
    x, y = (float(v) for v in state["agent_pos"][:2])
    return (round(x / 0.05), round(y / 0.05), round(math.degrees(float(state["heading"][0])) / 5) % 72,
            tuple(state["held"].nonzero().flatten().tolist()))


def erase_loops(pairs: list[tuple]) -> list[tuple]:
    """The loop-free path of an episode: when the robot comes back to a pose it acted from
    before, the pairs in between were a detour and are dropped (hindsight: only the
    actions on the way that led to success are "successful (state, action) pairs")."""
    path: list[tuple] = []
    index: dict[tuple, int] = {}
    for pair in pairs:
        key = pair[4]
        if key in index:
            cut = index[key]
            for dropped in path[cut:]:
                index.pop(dropped[4], None)
            path = path[:cut]
        index[key] = len(path)
        path.append(pair)
    return path


def cost(before: TensorDict, env: LLfTCEnv, goal: SubGoal, verb: Action, obj: int, succeeded: bool,
         completed: bool) -> float:
    """B(s, a) (Eq. 2 as a cost) of the pair just executed from ``before`` towards ``goal``
    (the sub-goal active before the action; ``env.state`` is the state after it)."""
    return optimality(before, verb, env.state, goal, env.object_names, completes_goal=completed,
                      obj_index=obj, succeeded=succeeded)


class ExploreActor:
    """Training: the initial policy pi."""

    def __init__(self, pi, rng: np.random.Generator):
        self.pi, self.rng = pi, rng

    def reset(self, env: LLfTCEnv) -> None:
        self.pi.reset(env.state, env.room_bounds, grid=env.navgrid, object_verbs=env.object_verbs)

    def propose(self, env: LLfTCEnv, last_success: bool) -> Proposal:
        verb, obj = self.pi.act(env.state, env.subgoal, env.object_names, last_success, self.rng)
        return Proposal(Action(verb), int(obj), "pi")


class PiActor(ExploreActor):
    """Test with pi alone (the paper's RRT column): same as exploring, nothing learned."""


class GreedyActor:
    """Test with pi_theta alone: the highest-logit verb that has not failed in this state."""

    def __init__(self, net: PolicyNet, feature_set: str):
        self.net, self.feature_set = net, feature_set
        self.failed: set[int] = set()

    def reset(self, env: LLfTCEnv) -> None:
        self.failed = set()

    def propose(self, env: LLfTCEnv, last_success: bool) -> Proposal:
        if last_success:
            self.failed = set()
        valid = torch.ones(NUM_ACTIONS, dtype=torch.bool)
        valid[list(self.failed)] = False
        valid[Action.Done] = False  # Done is for the policy to learn only via B; never greedy here
        if not valid.any():
            self.failed = set()
            valid = torch.ones(NUM_ACTIONS, dtype=torch.bool)
        with torch.no_grad():
            verb = Action(self.net.greedy(features(env.state, self.feature_set), valid))
        self.failed.add(int(verb))
        return Proposal(verb, object_for(verb, env), "pi_theta")


class RandomActor:
    """Test with uniformly random valid verbs (the floor): navigation verbs always, an
    interaction only on a reachable object it applies to."""

    def __init__(self, sample):  # sample(valid_mask) -> index (RandomMethod.sample_action)
        self.sample = sample

    def reset(self, env: LLfTCEnv) -> None:
        pass

    def propose(self, env: LLfTCEnv, last_success: bool) -> Proposal:
        valid = torch.zeros(NUM_ACTIONS, dtype=torch.bool)
        for v in Action:
            valid[v] = v not in TAKES_OBJECT and v is not Action.Done
        options: dict[Action, list[int]] = {}
        for i in np.flatnonzero(env.state["reachable"].numpy()):
            for v in applicable_verbs(env.state, int(i)):
                options.setdefault(v, []).append(int(i))
        for v in options:
            valid[v] = True
        verb = Action(self.sample(valid))
        objs = options.get(verb, [-1])
        obj = objs[0] if len(objs) == 1 else objs[self.sample(torch.ones(len(objs), dtype=torch.bool))]
        return Proposal(verb, obj, "random")


@dataclass
class Choice:
    """A simulated candidate: its outcome and the simulator state after it."""

    proposal: Proposal
    result: ActionResult
    completed: int
    after: EnvSnapshot
    B: float

    @property
    def rank(self) -> tuple[int, float]:
        return (0 if self.completed else 1, self.B)


class LLfTCActor:
    """Test (Eq. 4): simulate pi's and pi_theta's candidates from a saved state, execute the best.

    When no candidate can be executed (all B = +inf), pi is asked again, up to
    ``pi_retries`` times ("discard the action and pick a new action according to pi").
    """

    def __init__(self, pi, rng: np.random.Generator, net: PolicyNet, feature_set: str, pi_retries: int = 4):
        self.explore = ExploreActor(pi, rng)
        self.greedy = GreedyActor(net, feature_set)
        self.pi_retries = pi_retries

    def reset(self, env: LLfTCEnv) -> None:
        self.explore.reset(env)
        self.greedy.reset(env)

    def choose(self, env: LLfTCEnv, last_success: bool) -> tuple[Choice, str]:
        """The best candidate (the env is left in the state after it) and who proposed it."""
        root = env.snapshot()
        before, goal = env.state, env.subgoal
        cands = [self.greedy.propose(env, True), self.explore.propose(env, last_success)]
        if (cands[0].verb, cands[0].obj) == (cands[1].verb, cands[1].obj):
            cands = [Proposal(cands[0].verb, cands[0].obj, "both")]
        best: Choice | None = None
        retries = 0
        while cands:
            c = cands.pop(0)
            env.restore(root)
            result, completed = env.step_action(c.verb, c.obj)
            b = cost(before, env, goal, c.verb, c.obj, result.success, completed > 0)
            choice = Choice(c, result, completed, env.snapshot(), b)
            if best is None or choice.rank < best.rank:
                best = choice
            if not cands and best.B == math.inf and retries < self.pi_retries:
                retries += 1
                env.restore(root)
                cands.append(self.explore.propose(env, False))
        env.restore(best.after)
        return best, best.proposal.by


def run_episode(env: LLfTCEnv, actor, seed: int, max_actions: int, feature_set: str,
                keep_pairs: bool = False,
                on_step: Callable[[LLfTCEnv, int], str | None] | None = None) -> EpisodeResult:
    """Reset ``env`` with ``seed`` and act until the goal task holds or ``max_actions``.

    ``keep_pairs`` records the executed (state, action, B) pairs; a pair whose action
    completed a sub-goal gets B = -inf, so the buffer's shrink (lowest B kept) keeps it
    before any move. By Eq. 2 alone it would have B = 0 and lose to every progress move
    (B < 0): the buffer then held only MoveAhead pairs and pi_theta never learned to pick
    the apple up. Eq. 4's text ranks "the action that is successful" first; so does this.

    ``on_step(env, actions)`` is called after the reset (``actions`` = 0) and after every
    executed action; a non-empty string it returns ends the episode at once as a failure
    with that string as its reason (the trainer's simulator-fault check; video frames).
    """
    t0 = time.perf_counter()
    env.reset(seed=seed)
    actor.reset(env)
    stop = on_step(env, 0) if on_step is not None else None
    chosen: Counter[str] = Counter()
    pairs: list[tuple] = []
    actions = failed = 0
    last_success = True
    reason = ""
    while not stop and not env.complete and actions < max_actions:
        before, goal = env.state, env.subgoal
        if isinstance(actor, LLfTCActor):
            choice, by = actor.choose(env, last_success)
            prop, result, b = choice.proposal, choice.result, choice.B
        else:
            prop = actor.propose(env, last_success)
            result, completed = env.step_action(prop.verb, prop.obj)
            b = cost(before, env, goal, prop.verb, prop.obj, result.success, completed > 0) if keep_pairs else 0.0
            if completed:
                b = -math.inf  # the buffer keeps a (sub-)goal-completing pair first: see run_episode
            by = prop.by
        chosen[by] += 1
        actions += 1
        last_success = result.success
        if not result.success:
            failed += 1
            reason = result.reason
        elif keep_pairs:
            pairs.append((features(before, feature_set), int(prop.verb), int(prop.obj), float(b), pose_key(before)))
        if on_step is not None:
            stop = on_step(env, actions)
    done = env.complete and not stop
    return EpisodeResult(done, actions, failed, dict(chosen), time.perf_counter() - t0, pairs,
                         "" if done else stop or
                         f"no completion in {max_actions} actions (last failure: {reason or 'none'})")
