"""One episode: reset, act until the episode contract ends it, count what happened.

:func:`run_episode` runs any actor (:mod:`~llftc_bench.agents.actors`,
:mod:`~llftc_bench.agents.lookahead`). Every attempted action counts toward ``max_actions``
and failed ones are also counted apart (the paper's Table 3 "fails"). With ``keep_pairs``
the executed (state, action, B) pairs come back as :class:`Pair` records;
:func:`erase_loops` keeps those of the episode's loop-free path (what the trainer adds to
the shared buffer).

The env may be an :class:`~llftc_bench.env.llftc_env.LLfTCEnv` or any ``EnvBase`` that
wraps one (a ``TransformedEnv``): every action of pi, pi_theta and the random actor goes
through TorchRL's ``env.step`` with a TensorDict action (``action``, ``object``); the actors
read the documented extras of the LLfTCEnv under it (:func:`~llftc_bench.env.llftc_env.base_of`).
Every path steps through the env's one step function, so an episode ends where the episode
contract ends it (:mod:`llftc_bench.sim.actions.episode`): the reset sets the benchmark's contract,
:func:`~llftc_bench.sim.actions.episode.benchmark_contract` (``max_actions`` actions; a dropped goal
object does not end the episode), and the loop runs until ``LLfTCEnv.episode_over``.
The lookahead of Eq. 4 simulates its candidates on that base env (snapshot, step, restore)
and leaves it in the chosen candidate's state, so its executed action is not a TorchRL step.
``fast=True`` executes with ``LLfTCEnv.step_action`` instead of ``env.step`` (the same
simulation, without building the step's TensorDicts): the trainer's choice for a bare
LLfTCEnv, where TorchRL's step bookkeeping took about a fifth of a pi_theta episode's time
(``benchmarks/suite_cost.py --breakdown``); ``benchmarks/torchrl_path.py`` measures both.
"""
from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import torch
from tensordict import TensorDict

from llftc_bench.agents.actors import cost
from llftc_bench.agents.lookahead import LLfTCActor
from llftc_bench.env.llftc_env import LLfTCEnv, base_of
from llftc_bench.llftc.buffer import ACTION, B_KEY, EPISODE, EPOCH, FEATURES, OBJECT, TASK
from llftc_bench.llftc.features import features
from llftc_bench.sim.actions.episode import benchmark_contract


@dataclass(frozen=True)
class Pair:
    """One executed (state, action) pair of an episode, before it becomes a buffer entry.

    ``features`` is pi_theta's input for the state the action was taken from, ``verb`` the
    action's index in ``Action``, ``obj`` its object (-1: none), ``B`` its optimality cost
    (``-inf`` for a sub-goal-completing action, see :func:`run_episode`) and ``pose`` where
    the robot acted from (:func:`pose_key`, what :func:`erase_loops` compares).
    """

    features: torch.Tensor
    verb: int
    obj: int
    B: float
    pose: tuple


@dataclass
class EpisodeResult:
    """What one episode did: success, actions attempted and failed, which policy chose how
    many actions (``chosen_by``), seconds, the kept pairs, and why it failed (``reason``)."""

    success: bool
    actions: int
    failed_actions: int
    chosen_by: dict[str, int]
    wall_time: float
    pairs: list[Pair] = field(default_factory=list)
    reason: str = ""  # why the episode ended without success


def buffer_entries(pairs: Sequence[Pair], task: int, epoch: int, episode: int) -> TensorDict:
    """``pairs`` as the rows :meth:`~llftc_bench.llftc.buffer.SharedBuffer.extend` takes,
    tagged with the task, epoch and episode they came from (``pairs`` must not be empty)."""
    n = len(pairs)
    return TensorDict({
        FEATURES: torch.stack([p.features for p in pairs]),
        ACTION: torch.tensor([p.verb for p in pairs], dtype=torch.int64),
        OBJECT: torch.tensor([p.obj for p in pairs], dtype=torch.int64),
        B_KEY: torch.tensor([p.B for p in pairs], dtype=torch.float32),
        TASK: torch.full((n,), task, dtype=torch.int64),
        EPOCH: torch.full((n,), epoch, dtype=torch.int64),
        EPISODE: torch.full((n,), episode, dtype=torch.int64),
    }, batch_size=[n])


def pose_key(state: TensorDict, subgoal: int) -> tuple:
    """Where the robot is, as a hashable key: position (5 cm), heading (5 degrees), held
    object, and ``subgoal``, the index of the sub-goal it was working on. A pose revisited
    after a sub-goal was completed is not a loop: a toggle or an open changes nothing the
    pose holds, so without the index the next action from the same pose would read as a
    loop back and erase the toggle or open itself, and a multi-step task would keep no pair
    of its first sub-goal. A one-goal task's index is always 0."""
    x, y = (float(v) for v in state["agent_pos"][:2])
    return (round(x / 0.05), round(y / 0.05), round(math.degrees(float(state["heading"][0])) / 5) % 72,
            tuple(state["held"].nonzero().flatten().tolist()), subgoal)


def erase_loops(pairs: Sequence[Pair]) -> list[Pair]:
    """The loop-free path of an episode: when the robot comes back to a pose it acted from
    before, the pairs in between were a detour and are dropped (hindsight: only the
    actions on the way that led to success are "successful (state, action) pairs")."""
    path: list[Pair] = []
    index: dict[tuple, int] = {}
    for pair in pairs:
        key = pair.pose
        if key in index:
            cut = index[key]
            for dropped in path[cut:]:
                index.pop(dropped.pose, None)
            path = path[:cut]
        index[key] = len(path)
        path.append(pair)
    return path


def _torchrl_step(env, td: TensorDict, verb: int, obj: int) -> TensorDict:
    """One ``env.step`` with the action (verb, object); returns the next step's input (its
    ``"next"``). A verb without an object gets object 0 (the env ignores it; -1 is outside
    the object spec)."""
    td.set("action", torch.tensor(int(verb), dtype=torch.int64))
    td.set("object", torch.tensor(max(int(obj), 0), dtype=torch.int64))
    return env.step(td).get("next")


def run_episode(env, actor, seed: int, max_actions: int, feature_set: str,
                keep_pairs: bool = False,
                on_step: Callable[[LLfTCEnv, int], str | None] | None = None,
                start: str = "jitter", fast: bool = False, cut_loops: bool = False,
                escape_loops: bool = False) -> EpisodeResult:
    """Reset ``env`` with ``seed`` (and ``start``, see :mod:`llftc_bench.env.start`) and act
    until the episode contract ends the episode: the goal task holds, or ``max_actions``
    actions (:func:`~llftc_bench.sim.actions.episode.benchmark_contract`; the actors of the benchmark
    never say ``Done``).

    ``keep_pairs`` records the executed (state, action, B) pairs; a pair whose action
    completed a sub-goal gets B = -inf, so the buffer's shrink (lowest B kept) keeps it
    before any move. By Eq. 2 alone it would have B = 0 and lose to every progress move
    (B < 0), and a full buffer would keep moves only, never the interaction that completes
    the goal. Eq. 4's text ranks "the action that is successful" first; so does this.

    ``on_step(env, actions)`` is called after the reset (``actions`` = 0) and after every
    executed action; a non-empty string it returns ends the episode at once as a failure
    with that string as its reason (the trainer's simulator-fault check; video frames). It
    gets the LLfTCEnv under ``env``.

    ``cut_loops`` (for an actor with ``decision_key``, the greedy pi_theta): when the key
    repeats, the actor is back in the state (to the key's rounding: centimetres and
    centiradians) and the failed-verb memory of an earlier action, and would repeat what it
    did since; with the deterministic backends (teleport navigation, magic grasp) the
    episode then cycles to the budget. It ends there as a failure counted as
    ``max_actions`` actions (what the full run records), with the reason saying so; its
    ``failed_actions`` and ``chosen_by`` count only what was executed. That the rounding
    hides no escape from the cycle is checked, not proved: ``benchmarks/cut_loops.py`` runs
    a config with and without the cut and compares every test episode's success and
    action count (the default run: identical, docs/performance.md). A cut does change
    the scene's PhysX history (fewer actions before the next reset), so a later episode in
    that scene may choose differently where two choices tie.

    ``escape_loops`` (with ``cut_loops``): a repeated key does not end the episode; the
    actor then avoids the verbs it already took from that key in this episode (its
    ``avoid`` set: a tabu memory of the episode's decisions, so the greedy policy takes its
    next-best verb where its best one led back). The episode is cut as above only when every
    verb has been taken from the key. Off, the actor's choices are those of the plain cut.
    """
    t0 = time.perf_counter()
    base = base_of(env)
    td = env.reset(seed=seed, start=start, contract=benchmark_contract(max_actions))
    actor.reset(base)
    stop = on_step(base, 0) if on_step is not None else None
    chosen: Counter[str] = Counter()
    pairs: list[Pair] = []
    actions = failed = 0
    last_success = True
    reason = ""
    taken: dict[tuple, set[int]] | None = {} if cut_loops and hasattr(actor, "decision_key") else None
    tried: set[int] = set()
    while not stop and not base.episode_over:
        if taken is not None:
            tried = taken.setdefault(actor.decision_key(base, last_success), set())
            if tried and not (escape_loops and actor.can_avoid(tried)):
                stop = (f"cycle: the state of action {actions} repeated"
                        + (", every verb taken from it" if escape_loops else "")
                        + f", cut and counted as the budget of {max_actions}")
                actions = max_actions
                break
            actor.avoid = tried
        before, goal, stage = base.state, base.subgoal, base.subgoal_index
        if isinstance(actor, LLfTCActor):
            choice, by = actor.choose(base, last_success)
            prop, success, why, b = choice.proposal, choice.result.success, choice.result.reason, choice.B
        else:
            prop = actor.propose(base, last_success)
            if taken is not None:
                tried.add(int(prop.verb))
            if fast:
                result, completed = base.step_action(prop.verb, prop.obj)
                success, why = result.success, result.reason
            else:
                reached = base.subgoal_index
                td = _torchrl_step(env, td, prop.verb, prop.obj)
                success, why = bool(td["action_success"]), td["reason"]
                completed = base.subgoal_index - reached
            b = cost(before, base, goal, prop.verb, prop.obj, success, completed > 0) if keep_pairs else 0.0
            if completed:
                b = -math.inf  # the buffer keeps a (sub-)goal-completing pair first: see run_episode
            by = prop.by
        chosen[by] += 1
        actions += 1
        last_success = success
        if not success:
            failed += 1
            reason = why
        elif keep_pairs:
            pairs.append(Pair(features(before, feature_set), int(prop.verb), int(prop.obj), float(b), pose_key(before, stage)))
        if on_step is not None:
            stop = on_step(base, actions)
    done = base.complete and not stop
    return EpisodeResult(done, actions, failed, dict(chosen), time.perf_counter() - t0, pairs,
                         "" if done else stop or
                         f"no completion in {max_actions} actions (last failure: {reason or 'none'})")
