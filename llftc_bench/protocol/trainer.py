"""The trainer: works off a run's schedule, one episode per step (paper section 3.4).

Per step (:mod:`~llftc_bench.protocol.schedule`), the loop is
step -> episode -> buffer -> ``method.update`` -> callbacks:

- a :class:`~llftc_bench.protocol.schedule.TrainStep` (task k, epoch e): pi explores task
  k; the executed pairs of a completed episode enter the shared buffer with their B; the
  buffer shrinks to its capacity (lowest B kept) and the method updates pi_theta. The
  first episode of a task visit calls ``method.before_task``, the last ``method.after_task``.
- a :class:`~llftc_bench.protocol.schedule.TestStep`: one test episode of a policy of the
  run's :class:`~llftc_bench.protocol.plan.TestPlan` on a task; pi_theta (alone or in the
  LLfTC lookahead) in a test of task j is ``method.net_for(j)``: the one net of most methods,
  task j's own of ``single``. The first test episode of each row of a run that learns is
  preceded by ``method.before_test(buffer)`` (``gdumb`` trains there); on resume a row already
  begun is not prepared again (what the hook did is in the method's checkpointed state).

A method with ``stores_logits`` (DER++) has its pairs enter the buffer with
``method.entry_logits(task, features)``: pi_theta's output after the episode, before the
update that follows it. Other methods' pairs enter without logits.

Then ``on_episode(record, done, total)`` and, every ``checkpoint_every`` steps, at the end
and at a stop, ``on_checkpoint(trainer)`` (the CLI writes ``checkpoint.pt`` and ``results.json``
there: :mod:`llftc_bench.outputs.checkpoint`). What is checkpointed is
:meth:`Trainer.state_dict`: cursor, episodes, method, buffer, the random actor's generator.

Departures from the paper, by intent: only completed episodes add pairs to the buffer
(the paper adds every pair but learns only "once the robot finishes the task"; a timed-out
episode's pairs would teach the walk that failed), and only the pairs of the episode's
loop-free path (:func:`~llftc_bench.agents.rollout.erase_loops`: a detour that came back
to a pose it left is dropped); the goal-completing pair ranks first (B = -inf, see
:func:`~llftc_bench.agents.rollout.run_episode`). Test episodes of every row, policy and
method use the same seeds (seed ``i`` of task ``j`` depends on the run's seed, j and i
only), and start from a pose drawn from that seed over the reachable lattice
(``test_start="lattice"``), so rows differ only by what was learned and methods are
compared on the same episodes (paired).

Resuming: every episode's randomness comes from its own seed, and all learning state is in
the state dict, so a resumed run ends with the results of an uninterrupted one. A stop
requested from outside (:meth:`Trainer.request_stop`: Ctrl-C, SIGTERM) takes effect between
two steps, after a checkpoint, so a checkpoint never holds half a step. A NaN/inf loss or
gradient, or a loss above the method's ``max_loss``, raises its ``DivergedError`` out of :meth:`Trainer.run` before
anything of that step is checkpointed. A simulator fault
(:func:`~llftc_bench.protocol.faults.simulator_fault`) ends that episode as a failure.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from torchrl.envs import EnvBase

from llftc_bench.agents.actors import ExploreActor, RandomActor
from llftc_bench.agents.rollout import EpisodeResult, buffer_entries, erase_loops, run_episode
from llftc_bench.env.llftc_env import LLfTCEnv, base_of
from llftc_bench.llftc.buffer import FEATURES, LOGITS, SharedBuffer
from llftc_bench.methods.base import Method
from llftc_bench.protocol.assemble import RunProgress
from llftc_bench.protocol.faults import simulator_fault
from llftc_bench.protocol.plan import TestPlan
from llftc_bench.protocol.policies import build_actor
from llftc_bench.protocol.results import EpisodeRecord
from llftc_bench.protocol.schedule import Step, TestStep, TrainStep

TRAIN_SEED_BASE = 1_000_003  # episode seed = seed * TRAIN_SEED_BASE + episode number (no overlap with tests)
#: method stats summed over the run into ``method_stats`` of the results
SUMMED_STATS = ("projections", "fallbacks", "step_projections", "step_fallbacks")


class RunInterrupted(Exception):
    """Raised by :meth:`Trainer.run` when it stopped early, after ``on_checkpoint``
    (``stop_after`` or :meth:`Trainer.request_stop`)."""


@dataclass
class TaskSlot:
    """Task k of the sequence: its scene name, goal task and environment factory.

    ``make_env`` returns a TorchRL ``EnvBase``: an :class:`LLfTCEnv` or anything wrapping
    one (a ``TransformedEnv``; the trainer reaches the LLfTCEnv's extras with
    :func:`~llftc_bench.env.llftc_env.base_of`). The :class:`Trainer` calls each distinct
    factory once and puts the env in ``env`` (slots that share a factory share the env).
    """

    scene: str
    task: str
    make_env: Callable[[], EnvBase]
    env: EnvBase | None = None


class EpisodeHook(Protocol):
    """What ``test_hook`` returns for a test step (e.g. a video): called after the reset
    and after each action, then ``finish()`` once the episode ended."""

    def on_step(self, env: LLfTCEnv, actions: int) -> None: ...

    def finish(self) -> None: ...


def _bare(env: EnvBase) -> bool:
    """Whether ``env`` is an LLfTCEnv itself: its episodes act through ``step_action``
    directly (the same simulation as ``env.step``, without TorchRL's TensorDicts of every
    step); a wrapped env acts through ``env.step``, so that its transforms see every action."""
    return base_of(env) is env


@dataclass(frozen=True)
class TrainerOptions:
    """How a run's episodes are played and reported.

    ``feature_set``: pi_theta's input features (``llftc.features``); ``protocol``, ``epochs``,
    ``test_episodes``: those the schedule was built with (the results report them);
    ``max_actions``: actions per training episode (paper: 200); ``seed``: the run's seed
    (episode seeds derive from it; it seeds the random actor); ``test_seed_offset``: test
    episode seeds start there (apart from training seeds); ``test_start``: how a test episode
    starts (``lattice``: anywhere on the reachable lattice, objects varied; ``jitter``: the
    training start; :mod:`llftc_bench.env.start`); ``train_start``: how a training episode
    starts (default ``jitter``, the paper's); ``cut_loops``: end a pi_theta test episode
    whose state repeats, ``escape_loops``: take the next-best verb there instead, until every
    verb was taken (``run_episode``); ``test_max_actions``: the test episodes' budget (None:
    ``max_actions``); ``checkpoint_every``: steps between two ``on_checkpoint`` calls.
    """

    feature_set: str
    protocol: str
    epochs: int
    test_episodes: int
    max_actions: int
    seed: int
    test_seed_offset: int = 100000
    test_start: str = "lattice"
    train_start: str = "jitter"
    cut_loops: bool = True
    escape_loops: bool = False
    test_max_actions: int | None = None
    checkpoint_every: int = 1


@dataclass(frozen=True)
class TrainerHooks:
    """What the trainer calls: ``on_episode(record, steps done, total)`` after each episode,
    ``on_checkpoint(trainer)`` when a checkpoint is due, ``test_hook(step)`` at each test
    step (an :class:`EpisodeHook` it returns sees the episode)."""

    on_episode: Callable[[EpisodeRecord, int, int], None] | None = None
    on_checkpoint: Callable[[Trainer], None] | None = None
    test_hook: Callable[[TestStep], EpisodeHook | None] | None = None


class Trainer:
    """Works off a schedule of train and test episodes for one run on a task sequence.

    Args:
        slots: the task sequence (scene + env factory per task).
        method: the learning rule (owns pi_theta and its optimizer); None for a plan that
            does not learn.
        plan: whether the run learns and which policies it tests (``protocol.plan``).
        buffer: the one shared replay buffer.
        make_pi: builds a fresh initial policy (pi) for an episode.
        schedule: the steps (``protocol.schedule.build_schedule``), built by the run's builder.
        options: :class:`TrainerOptions`.
        hooks: :class:`TrainerHooks` (default: none).
    """

    def __init__(self, *, slots: list[TaskSlot], method: Method | None, plan: TestPlan, buffer: SharedBuffer,
                 make_pi: Callable[[], object], schedule: list[Step], options: TrainerOptions,
                 hooks: TrainerHooks | None = None):
        o = options
        if o.epochs < 1 or o.test_episodes < 0 or o.checkpoint_every < 1:
            raise ValueError(f"epochs={o.epochs} (>= 1), test_episodes={o.test_episodes} (>= 0), "
                             f"checkpoint_every={o.checkpoint_every} (>= 1): a value is out of range")
        if plan.learns and method is None:
            raise ValueError("a plan that learns needs a method (a learning rule); pass one, or a plan without learning")
        self.slots, self.method, self.plan, self.buffer = slots, method, plan, buffer
        built: dict[int, EnvBase] = {}
        for slot in slots:  # one env per distinct factory
            if slot.env is None:
                if id(slot.make_env) not in built:
                    built[id(slot.make_env)] = slot.make_env()
                slot.env = built[id(slot.make_env)]
        #: the distinct envs of the run (close them when done)
        self.envs: list[EnvBase] = list({id(s.env): s.env for s in slots}.values())
        self.make_pi, self.options, self.hooks = make_pi, options, hooks or TrainerHooks()
        self.feature_set = o.feature_set  # read by the test policies' builders (protocol.policies.ActorInputs)
        self.test_max_actions = o.test_max_actions or o.max_actions
        self.schedule: list[Step] = schedule
        #: one random actor for the whole run: its generator runs on across test episodes
        self.random_actor = RandomActor(o.seed) if "random" in plan.policies else None
        self.cursor = 0
        self.episodes: list[EpisodeRecord] = []
        self.train_episode = 0
        self.method_stats: dict[str, float] = {}
        self.wall_time = 0.0
        self.stop_requested: str | None = None

    # ------------------------------------------------------------------ one step
    def _actor(self, policy: str, rng: np.random.Generator, task: int):
        """The actor of a test of ``task`` (:data:`~llftc_bench.protocol.policies.TEST_POLICIES`): pi_theta
        is ``method.net_for(task)`` (one net for most methods)."""
        return build_actor(self, policy, rng, task)

    def _record(self, task: int, phase: str, policy: str, seed: int, res: EpisodeResult, **extra: Any
                ) -> EpisodeRecord:
        return EpisodeRecord(task=task, scene=self.slots[task].scene, phase=phase, policy=policy, seed=seed,
                             success=res.success, actions=res.actions, failed_actions=res.failed_actions,
                             chosen_by=res.chosen_by, wall_time=round(res.wall_time, 4), reason=res.reason, **extra)

    def _train(self, step: TrainStep) -> EpisodeRecord:
        k, e = step.task, step.epoch
        slot = self.slots[k]
        if step.first:
            self.method.before_task(k, self.buffer)
        seed = self.options.seed * TRAIN_SEED_BASE + self.train_episode
        rng = np.random.default_rng([self.options.seed, self.train_episode, 1])
        res = run_episode(slot.env, ExploreActor(self.make_pi(), rng), seed, self.options.max_actions,
                          self.feature_set, keep_pairs=True, on_step=lambda env, n: simulator_fault(env),
                          start=self.options.train_start, fast=_bare(slot.env))
        pairs = erase_loops(res.pairs) if res.success else []
        if pairs:
            td = buffer_entries(pairs, task=k, epoch=e, episode=self.train_episode)
            if self.method.stores_logits:
                td.set(LOGITS, self.method.entry_logits(k, td.get(FEATURES)))
            self.buffer.extend(td)
        self.buffer.shrink()
        stats = self.method.update(k, self.buffer)
        for key in SUMMED_STATS:
            if key in stats:
                self.method_stats[key] = self.method_stats.get(key, 0.0) + float(stats[key])
        if step.last:
            self.method.after_task(k, self.buffer)
        self.train_episode += 1
        return self._record(k, "train", "pi", seed, res, epoch=e, loss=stats.get("loss"),
                            buffer_size=len(self.buffer))

    def _test(self, step: TestStep) -> EpisodeRecord:
        j, i = step.task, step.i
        seed = self.options.seed * TRAIN_SEED_BASE + self.options.test_seed_offset + j * 1000 + i
        rng = np.random.default_rng([self.options.seed, j, i, 2])
        hook = self.hooks.test_hook(step) if self.hooks.test_hook is not None else None
        if self.method is not None and self.plan.learns and self._first_of_row():
            self.method.before_test(self.buffer)

        def on_step(env: LLfTCEnv, n: int) -> str | None:
            if hook is not None:
                hook.on_step(env, n)
            return simulator_fault(env)

        env = self.slots[j].env
        res = run_episode(env, self._actor(step.policy, rng, j), seed, self.test_max_actions,
                          self.feature_set, on_step=on_step, start=self.options.test_start, fast=_bare(env),
                          cut_loops=self.options.cut_loops, escape_loops=self.options.escape_loops)  # only the greedy actor has a decision_key
        if hook is not None:
            hook.finish()
        return self._record(j, "test", step.policy, seed, res, row=step.row)

    def _first_of_row(self) -> bool:
        """Whether the step at the cursor (a test step) is its row's first."""
        if self.cursor == 0:
            return True
        prev = self.schedule[self.cursor - 1]
        return not isinstance(prev, TestStep) or prev.row != self.schedule[self.cursor].row

    # ------------------------------------------------------------------ the loop
    def request_stop(self, why: str) -> None:
        """Stop after the step in progress (with a checkpoint): :meth:`run` then raises
        :class:`RunInterrupted`. Safe to call from a signal handler."""
        self.stop_requested = why

    @property
    def finished(self) -> bool:
        return self.cursor >= len(self.schedule)

    def progress(self) -> RunProgress:
        """What the run has done so far, as typed data (:func:`llftc_bench.protocol.assemble.assemble` reads it and
        copies what the results keep)."""
        return RunProgress(n_tasks=len(self.slots), schedule=self.schedule, cursor=self.cursor,
                           episodes=self.episodes, plan=self.plan, protocol=self.options.protocol,
                           epochs=self.options.epochs, test_max_actions=self.test_max_actions,
                           test_episodes=self.options.test_episodes,
                           wall_time=self.wall_time, method_stats=self.method_stats,
                           buffer_stats=self.buffer.stats())

    def _checkpoint(self) -> None:
        if self.hooks.on_checkpoint is not None:
            self.hooks.on_checkpoint(self)

    def run(self, stop_after: int | None = None) -> None:
        """Work off the schedule from the cursor.

        ``stop_after`` steps (tests of resuming), or a :meth:`request_stop`, raises
        :class:`RunInterrupted` after the checkpoint that follows the step in progress.
        """
        done_now = 0
        total = len(self.schedule)
        if self.cursor >= total:  # resumed from the last step's checkpoint: its results file may lag
            self._checkpoint()
        while self.cursor < total:
            t0 = time.perf_counter()
            step = self.schedule[self.cursor]
            rec = self._train(step) if isinstance(step, TrainStep) else self._test(step)
            self.episodes.append(rec)
            self.cursor += 1
            done_now += 1
            self.wall_time += time.perf_counter() - t0
            if self.hooks.on_episode is not None:
                self.hooks.on_episode(rec, self.cursor, total)
            if self.cursor % self.options.checkpoint_every == 0 or self.cursor == total:
                self._checkpoint()
            if self.cursor < total and (self.stop_requested or (stop_after is not None and done_now >= stop_after)):
                if self.cursor % self.options.checkpoint_every != 0:
                    self._checkpoint()
                raise RunInterrupted(f"stopped after step {self.cursor} of {total}"
                                     + (f" ({self.stop_requested})" if self.stop_requested else ""))

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict[str, Any]:
        """Everything a resumed run needs (plain Python, tensors and the records as dicts)."""
        return {"cursor": self.cursor, "episodes": [e.to_json() for e in self.episodes],
                "train_episode": self.train_episode,
                "method": None if self.method is None else self.method.state_dict(),
                "buffer": self.buffer.state_dict(), "method_stats": self.method_stats, "wall_time": self.wall_time,
                "random_actor": None if self.random_actor is None else self.random_actor.state_dict(),
                "schedule_len": len(self.schedule)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Inverse of :meth:`state_dict`; ValueError when it is of another schedule."""
        if state["schedule_len"] != len(self.schedule):
            raise ValueError(f"the checkpoint is of a schedule of {state['schedule_len']} steps, this run has "
                             f"{len(self.schedule)}; resume with the same config")
        self.cursor = state["cursor"]
        self.episodes = [EpisodeRecord.from_json(e) for e in state["episodes"]]
        self.train_episode, self.method_stats = state["train_episode"], state["method_stats"]
        self.wall_time = state["wall_time"]
        if self.method is not None:
            self.method.load_state_dict(state["method"])
        self.buffer.load_state_dict(state["buffer"])
        if self.random_actor is not None:
            self.random_actor.load_state_dict(state["random_actor"])
