"""The acting policies of a run that choose one action at a time (paper section 3.4).

An *actor* has ``reset(env)`` (a new episode) and ``propose(env, last_success) ->
Proposal`` (the next verb and object); :func:`~llftc_bench.agents.rollout.run_episode`
executes it. The actors here:

- :class:`ExploreActor` (training): pi's action; "if the action cannot be executed ...
  discard the action and pick a new action according to pi".
- :class:`PiActor` (test): pi alone (the paper's "RRT" column of Table 2).
- :class:`GreedyActor` (test): pi_theta alone, its best verb that has not just failed.
- :class:`RandomActor` (test): uniformly random valid verbs (the floor of the table). It
  owns its generator (``torch.Generator().manual_seed(seed)``), which is NOT reset between
  episodes: one actor serves every random test episode of a run, and its
  :meth:`RandomActor.state_dict` goes into the checkpoint.

The LLfTC test policy (Eq. 4, lookahead over pi's and pi_theta's candidates) is in
:mod:`~llftc_bench.agents.lookahead`. :func:`cost` is B(s, a), the optimality cost of an
executed pair (Eq. 2 read as a cost: lower is better).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential

from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.llftc.features import features
from llftc_bench.llftc.initial_policy import applicable_verbs
from llftc_bench.llftc.optimality import optimality
from llftc_bench.llftc.policy_module import pi_theta_policy
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.sim import state as S
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS, TAKES_OBJECT, Action
from llftc_bench.sim.goals import SubGoal

#: decimals of the float state entries in :meth:`GreedyActor.decision_key` (m, rad)
KEY_DECIMALS = 2
#: the key of the greedy actor's verb mask in the tensordict it gives pi_theta's policy
VALID = "valid_verbs"


@dataclass
class Proposal:
    """An action an actor proposes: the verb, its object (-1: none) and who proposed it."""

    verb: Action
    obj: int
    by: str  # which policy proposed it: "pi", "pi_theta", "random" or "both" (lookahead)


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


def _allowed(blocked: set[int]) -> torch.Tensor:
    """The greedy actor's mask: every verb but ``blocked`` and Done (Done is for the policy to
    learn only via B; never greedy here)."""
    valid = torch.ones(NUM_ACTIONS, dtype=torch.bool)
    valid[list(blocked)] = False
    valid[Action.Done] = False
    return valid


class GreedyActor:
    """Test with pi_theta alone: the highest-logit verb that has not failed in this state.

    Its choice is that of the TorchRL policy :attr:`policy`
    (:func:`~llftc_bench.llftc.policy_module.pi_theta_policy`) with its own mask (:data:`VALID`:
    every verb but ``Done`` and those that failed since the last success): the same features,
    net and masked arg-max, called directly on the state (about two thirds of the time of the
    policy's TensorDict path, once per action), and applied to :func:`object_for`'s object.
    """

    def __init__(self, net: PolicyNet, feature_set: str):
        self.net, self.feature_set = net, feature_set
        self.failed: set[int] = set()
        #: verbs not to choose at the next propose: those already taken from the same
        #: decision key in this episode (``run_episode``'s ``escape_loops``; empty otherwise)
        self.avoid: set[int] = set()

    @cached_property
    def policy(self) -> TensorDictSequential:
        """The TorchRL policy of the same choice (built on first use: :meth:`propose` does not need it)."""
        return pi_theta_policy(self.net, self.feature_set, mask_key=VALID, object_mask_key=None)

    def reset(self, env: LLfTCEnv) -> None:
        self.failed, self.avoid = set(), set()

    @staticmethod
    def can_avoid(tried: set[int]) -> bool:
        """Whether a verb is left to choose when ``tried`` are avoided (Done never is chosen)."""
        return bool(_allowed(tried).any())

    def propose(self, env: LLfTCEnv, last_success: bool) -> Proposal:
        if last_success:
            self.failed = set()
        valid = _allowed(self.failed | self.avoid)
        if not valid.any():
            self.failed = set()
            valid = _allowed(self.avoid)
        with torch.no_grad():
            logits = self.net(features(env.state, self.feature_set))
        verb = Action(int(torch.argmax(logits.masked_fill(~valid, float("-inf")), dim=-1)))
        self.failed.add(int(verb))
        return Proposal(verb, object_for(verb, env), "pi_theta")

    def decision_key(self, env: LLfTCEnv, last_success: bool) -> tuple:
        """What the next :meth:`propose` depends on, as a hashable key: every state tensor
        (floats rounded to :data:`KEY_DECIMALS` decimals: centimetres and centiradians, the
        heading as its cosine and sine, so that float noise does not hide a repeat -- four RotateLeft give back the heading to
        5e-7 rad, and a resting object moves by up to 2 mm), the active sub-goal, and the
        verbs that failed since the last success (cleared by a success). When the key
        repeats within an episode the actor is back where it was and would repeat its
        actions since then (see ``run_episode``'s ``cut_loops``)."""
        state = env.state
        parts = []
        for k in sorted(state.keys()):
            v = state.get(k)
            if k == S.HEADING:  # as (cos, sin): -pi and pi are one heading
                v = torch.cat([torch.cos(v), torch.sin(v)])
            if v.is_floating_point():
                v = torch.round(v, decimals=KEY_DECIMALS) + 0.0  # + 0.0: -0.0 and 0.0 are one key
            parts.append(v.numpy().tobytes())
        return tuple(parts), env.subgoal_index, frozenset() if last_success else frozenset(self.failed)


class RandomActor:
    """Test with uniformly random valid verbs (the floor): navigation verbs always, an
    interaction only on a reachable object it applies to.

    Owns its generator, ``torch.Generator().manual_seed(seed)``; it runs on across
    episodes (build one actor per run) and :meth:`state_dict` / :meth:`load_state_dict`
    carry it through a checkpoint, so a resumed run draws what an uninterrupted one does.
    """

    def __init__(self, seed: int):
        self.generator = torch.Generator().manual_seed(seed)

    def reset(self, env: LLfTCEnv) -> None:
        pass

    def sample(self, valid: torch.Tensor) -> int:
        """A uniformly random index among ``valid`` (bool, shape (num_actions,) or (num_candidates,)).

        Raises ValueError when nothing is valid (the caller must then end the episode).
        """
        if valid.dtype != torch.bool or valid.dim() != 1:
            raise ValueError(f"valid has dtype {valid.dtype} shape {tuple(valid.shape)}: expected a 1-D bool mask")
        idx = torch.nonzero(valid.cpu()).flatten()
        if idx.numel() == 0:
            raise ValueError("valid has no True entry: no action can be executed; end the episode instead")
        return int(idx[torch.randint(idx.numel(), (1,), generator=self.generator)])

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

    def state_dict(self) -> dict[str, Any]:
        """The generator's state (a uint8 tensor)."""
        return {"generator": self.generator.get_state()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Inverse of :meth:`state_dict`."""
        self.generator.set_state(state["generator"])
