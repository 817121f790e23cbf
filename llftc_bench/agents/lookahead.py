"""The LLfTC test policy (the paper's Eq. 4): look ahead one action with pi and pi_theta.

:class:`LLfTCActor` asks pi_theta (greedy) and pi for a candidate each, simulates every
candidate from a saved simulator state (:meth:`~llftc_bench.env.llftc_env.LLfTCEnv.snapshot`),
and executes the best: a candidate that completes the sub-goal if any (the paper's "take the
action that is successful"), else the lowest B. Eq. 4's argmin alone would prefer a progress
move (B < 0) over the goal action (B = 0). When no candidate can be executed (all B = +inf),
pi is asked again, up to ``pi_retries`` times ("discard the action and pick a new action
according to pi").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from llftc_bench.agents.actors import ExploreActor, GreedyActor, Proposal, cost
from llftc_bench.env.llftc_env import EnvSnapshot, LLfTCEnv
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.sim.robot.drive import ActionResult


@dataclass
class Candidate:
    """A simulated candidate: its outcome and the simulator state after it (saved only
    while it is the best so far: no other candidate is ever restored)."""

    proposal: Proposal
    result: ActionResult
    completed: int
    after: EnvSnapshot | None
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

    def choose(self, env: LLfTCEnv, last_success: bool) -> tuple[Candidate, str]:
        """The best candidate (the env is left in the state after it) and who proposed it."""
        root = env.snapshot()
        before, goal = env.state, env.subgoal
        cands = [self.greedy.propose(env, True), self.explore.propose(env, last_success)]
        if (cands[0].verb, cands[0].obj) == (cands[1].verb, cands[1].obj):
            cands = [Proposal(cands[0].verb, cands[0].obj, "both")]
        best: Candidate | None = None
        retries = 0
        while cands:
            c = cands.pop(0)
            env.restore(root)
            result, completed = env.step_action(c.verb, c.obj)
            b = cost(before, env, goal, c.verb, c.obj, result.success, completed > 0)
            choice = Candidate(c, result, completed, None, b)
            if best is None or choice.rank < best.rank:
                choice.after = env.snapshot()
                best = choice
            if not cands and best.B == math.inf and retries < self.pi_retries:
                retries += 1
                env.restore(root)
                cands.append(self.explore.propose(env, False))
        env.restore(best.after)
        return best, best.proposal.by
