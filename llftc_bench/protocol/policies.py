"""The test policies: each name a test plan may list, and how the trainer builds its actor.

:data:`TEST_POLICIES` maps a policy name to the function that builds the actor of one test
episode (the Eq. 4 lookahead, greedy pi_theta, pi alone, random valid actions), in the order
error messages list them. A registry rather than an if-chain in the trainer, so that the
names a :class:`~llftc_bench.protocol.plan.TestPlan` accepts and the actors the trainer can
build are one table: adding a test policy is one entry here (and its name in
:data:`~llftc_bench.protocol.plan.FIXED_POLICIES` when nothing learned changes it).

A builder reads what it needs from :class:`ActorInputs` (the trainer has those attributes),
not from the whole trainer. The actor classes are imported inside the builders: the names
are needed by :mod:`~llftc_bench.protocol.plan` and, through it, by
:mod:`~llftc_bench.protocol.results`, which the leaderboard and the reports read without
torch; only a built actor needs ``llftc_bench.agents``.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from llftc_bench.agents.actors import GreedyActor, PiActor, RandomActor
    from llftc_bench.agents.lookahead import LLfTCActor
    from llftc_bench.methods.base import Method


class ActorInputs(Protocol):
    """What a test policy's actor is built from: pi's factory, the learning rule (its
    ``net_for(task)`` is pi_theta), pi_theta's input features and the run's one random actor."""

    make_pi: Callable[[], object]
    method: Method | None
    feature_set: str
    random_actor: RandomActor | None


#: builds the actor of a test episode of ``task`` from the run's inputs and the episode's generator
ActorBuilder = Callable[[ActorInputs, np.random.Generator, int], Any]


def _llftc(run: ActorInputs, rng: np.random.Generator, task: int) -> LLfTCActor:
    from llftc_bench.agents.lookahead import LLfTCActor

    return LLfTCActor(run.make_pi(), rng, run.method.net_for(task), run.feature_set)


def _pi_theta(run: ActorInputs, rng: np.random.Generator, task: int) -> GreedyActor:
    from llftc_bench.agents.actors import GreedyActor

    return GreedyActor(run.method.net_for(task), run.feature_set)


def _pi(run: ActorInputs, rng: np.random.Generator, task: int) -> PiActor:
    from llftc_bench.agents.actors import PiActor

    return PiActor(run.make_pi(), rng)


def _random(run: ActorInputs, rng: np.random.Generator, task: int) -> RandomActor | None:
    return run.random_actor  # one for the whole run: its generator runs on across test episodes


#: every test policy by name: the Eq. 4 lookahead, greedy pi_theta, pi alone, random valid actions
TEST_POLICIES: dict[str, ActorBuilder] = {
    "llftc": _llftc,
    "pi_theta": _pi_theta,
    "pi": _pi,
    "random": _random,
}


def build_actor(run: ActorInputs, policy: str, rng: np.random.Generator, task: int):
    """The actor of a test of ``task`` by ``policy``; ValueError on a name not in :data:`TEST_POLICIES`."""
    if policy not in TEST_POLICIES:
        raise ValueError(f"unknown test policy {policy!r}")
    return TEST_POLICIES[policy](run, rng, task)
