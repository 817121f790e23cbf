"""Training and test loops of the protocols (paper section 3.4), as a resumable schedule.

A run is a fixed list of *steps*, each one episode, worked off in order:

- ``train`` (task k, epoch e): pi explores task k; the executed pairs of a completed
  episode enter the shared buffer with their B; then the buffer shrinks to its capacity
  (lowest B kept) and the method updates pi_theta. The first episode of a task visit
  calls ``method.before_task``, the last one ``method.after_task``.
- ``test`` (row r, task j, policy p, i): one test episode of policy p on task j, filling
  row r of the matrices. Row 0 is before any training, row k after training through task
  k of the first pass; ``final`` after all training (cyclic, epochs > 1); ``c<e>.<k>``
  after task k of pass e when ``every_cycle`` is set.

Protocols: ``cyclic`` (the paper: each of ``epochs`` passes visits every task in order,
one episode per visit) and ``sequential`` (all epochs of task k, then task k+1).

Departures from the paper, by intent: only completed episodes add pairs to the buffer
(the paper adds every pair but learns only "once the robot finishes the task"; a timed-out
episode's pairs would teach the walk that failed), and only the pairs of the episode's
loop-free path (:func:`~llftc_bench.agents.episodes.erase_loops`: a detour that came back to a
pose it left is dropped); the goal-completing pair ranks first (B = -inf, see
:func:`~llftc_bench.agents.episodes.run_episode`). Test episodes of every row use the same
seeds, so rows differ only by what was learned. pi is tested once (row 0) and its row is
repeated: it does not learn, and its episodes depend only on their seeds.

Checkpoints: after every ``checkpoint_every`` steps the trainer writes ``checkpoint.pt``
and ``results.json`` atomically (temporary file, then rename); :meth:`Trainer.resume`
continues from the last one and ends with the results an uninterrupted run gives,
because every episode's randomness comes from its own seed and all learning state
(pi_theta, optimizer, method state, buffer, the method's generator) is checkpointed.
A stop requested from outside (:meth:`Trainer.request_stop`: Ctrl-C, SIGTERM) takes effect
between two steps, after a checkpoint, so a checkpoint never holds half a step.

Faults: a NaN/inf loss or gradient raises the method's ``NonFiniteLossError`` out of
:meth:`Trainer.run` before anything of that step is saved (the last checkpoint stays the
last good one). A simulator fault (:func:`simulator_fault`: an object below the floor or
out of the room, a non-finite or out-of-room robot state), checked once per action, ends
that episode as a failure with the fault as its ``reason``; the run goes on.
"""
from __future__ import annotations

import json
import math
import os
import resource
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict

from llftc_bench.agents.episodes import (
    EpisodeResult,
    ExploreActor,
    GreedyActor,
    LLfTCActor,
    PiActor,
    RandomActor,
    erase_loops,
    run_episode,
)
from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.evaluation.metrics import all_metrics, cycle_metrics
from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.methods.base import Method
from llftc_bench.outputs.video import EpisodeVideo, HeadCamera
from llftc_bench.sim import state as S

PROTOCOLS = ("cyclic", "sequential")
TRAIN_SEED_BASE = 1_000_003  # episode seed = seed * TRAIN_SEED_BASE + episode number (no overlap with tests)


class RunInterrupted(Exception):
    """Raised by :meth:`Trainer.run` when it stopped early, after writing a checkpoint
    (``stop_after`` or :meth:`Trainer.request_stop`)."""


#: how far (m) an object or the robot base may be outside the room's floor before it is a fault
ROOM_MARGIN = 0.25
#: an object whose centre is this far (m) below the floor has fallen through it
FLOOR_MARGIN = 0.05


def simulator_fault(env: LLfTCEnv) -> str | None:
    """Why ``env``'s current state is physically impossible, or None when it is fine.

    Reads only the state TensorDict (``env.state``, already read after each action), so it
    costs microseconds: a non-finite robot pose or object position ("diverged"), the robot
    base or a pickable object more than :data:`ROOM_MARGIN` outside the floor ("left the
    room"), a pickable object's centre more than :data:`FLOOR_MARGIN` below the floor ("fell
    through the floor").
    """
    st = env.state
    base = torch.cat([st[S.AGENT_POS].reshape(-1), st[S.HEADING].reshape(-1)])
    if not bool(torch.isfinite(base).all()):
        return f"simulator fault: the robot state diverged (agent_pos, heading = {base.tolist()})"
    x0, y0, x1, y1 = env.room_bounds
    m = ROOM_MARGIN
    x, y = float(base[0]), float(base[1])
    if not (x0 - m <= x <= x1 + m and y0 - m <= y <= y1 + m):
        return (f"simulator fault: the robot base left the room: at ({x:.2f}, {y:.2f}), the floor spans "
                f"({x0:.2f}, {y0:.2f}) to ({x1:.2f}, {y1:.2f})")
    pos = st[S.OBJECT_POS]
    bad = ~torch.isfinite(pos).all(dim=-1)
    if bool(bad.any()):
        name = env.object_names[int(torch.nonzero(bad)[0])]
        return f"simulator fault: the state of {name!r} diverged (position {pos[int(torch.nonzero(bad)[0])].tolist()})"
    for i, name in enumerate(env.layout.objects):  # pickables come first in object_names
        px, py, pz = (float(v) for v in pos[i])
        if pz < -FLOOR_MARGIN:
            return f"simulator fault: {name!r} fell through the floor (z = {pz:.2f} m at ({px:.2f}, {py:.2f}))"
        if not (x0 - m <= px <= x1 + m and y0 - m <= py <= y1 + m):
            return (f"simulator fault: {name!r} left the room: at ({px:.2f}, {py:.2f}, {pz:.2f}), the floor spans "
                    f"({x0:.2f}, {y0:.2f}) to ({x1:.2f}, {y1:.2f})")
    return None


@dataclass(frozen=True)
class TaskSlot:
    """Task k of the sequence: its scene name and environment."""

    scene: str
    task: str
    env: LLfTCEnv


def build_schedule(n_tasks: int, protocol: str, epochs: int, policies: list[str], test_episodes: int,
                   learns: bool, every_cycle: bool) -> list[dict]:
    """The run's steps in order (see the module docstring)."""
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol={protocol!r}: expected one of {list(PROTOCOLS)}")
    steps: list[dict] = []

    def test_row(row: str, first: bool = False) -> None:
        for j in range(n_tasks):
            for p in policies:
                if p in ("pi", "random") and not first:
                    continue  # not learned: tested once, repeated in every row
                for i in range(test_episodes):
                    steps.append({"kind": "test", "row": row, "task": j, "policy": p, "i": i})

    test_row("0", first=True)
    if not learns:
        return steps
    if protocol == "cyclic":
        for e in range(epochs):
            for k in range(n_tasks):
                steps.append({"kind": "train", "task": k, "epoch": e, "first": True, "last": True})
                if e == 0:
                    test_row(str(k + 1))
                elif every_cycle:
                    test_row(f"c{e}.{k + 1}")
        if epochs > 1 and not every_cycle:
            test_row("final")
    else:
        for k in range(n_tasks):
            for e in range(epochs):
                steps.append({"kind": "train", "task": k, "epoch": e, "first": e == 0, "last": e == epochs - 1})
            test_row(str(k + 1))
    return steps


def cycle_matrices(policies: dict, n_tasks: int, epochs: int) -> dict[str, dict[str, list]]:
    """Per policy, the (T+1, T) success and action matrices of every pass of the cyclic
    protocol from rows ``c<e>.<k>`` (tested with ``every_cycle``): pass 1 is rows 0..T of
    the first pass; pass e > 1 has as its row 0 the last row of pass e - 1. Empty when
    the run did not test every pass."""
    out = {}
    for p, m in policies.items():
        Rs, As = [m["success"]], [m["actions"]]
        for e in range(1, epochs):
            rows = [f"c{e}.{k}" for k in range(1, n_tasks + 1)]
            if not all(r in m for r in rows):
                break
            Rs.append([Rs[-1][-1]] + [m[r]["success"] for r in rows])
            As.append([As[-1][-1]] + [m[r]["actions"] for r in rows])
        if len(Rs) > 1:
            out[p] = {"success": Rs, "actions": As}
    return out


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_json_safe(v) for v in x]
    if isinstance(x, np.floating | np.integer):
        return _json_safe(x.item())
    return x


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """``write(tmp)`` then rename over ``path``: a kill never leaves a half-written file."""
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


class Trainer:
    """Runs a schedule of train and test episodes for one method on a task sequence.

    Args:
        slots: the task sequence (scene + env per task).
        method: the continual-learning method (owns pi_theta and its optimizer).
        buffer: the one shared replay buffer.
        make_pi: builds a fresh initial policy (pi) for an episode.
        feature_set: pi_theta's input features (``llftc.features``).
        protocol, epochs: see the module docstring.
        max_actions: actions per episode (paper: 200).
        seed: the run's seed (episode seeds derive from it).
        test_episodes: test episodes per (row, task, policy); test_seed_offset: test
            episode seeds start there (apart from training seeds).
        every_cycle: test after every task of every pass (cyclic).
        run_dir: where ``checkpoint.pt`` and ``results.json`` go.
        checkpoint_every: steps between checkpoints.
        meta: the fixed part of the result file (config, versions, ...).
        on_episode: called with each episode record (logging, progress).
        video_dir: when set, the test episodes of ``video_policies`` are recorded from the
            head camera into ``video_dir/<row>-<scene>-<policy>.mp4`` (the envs must be
            built with ``render=True``); None records nothing.
        video_policies: which test policies are recorded (default: the method's main one).
    """

    def __init__(self, *, slots: list[TaskSlot], method: Method, buffer: SharedBuffer,
                 make_pi: Callable[[], object], feature_set: str, protocol: str, epochs: int,
                 max_actions: int, seed: int, test_episodes: int, test_seed_offset: int,
                 every_cycle: bool, run_dir: Path, checkpoint_every: int, meta: dict,
                 on_episode: Callable[[dict, int, int], None] | None = None,
                 video_dir: Path | None = None, video_policies: tuple[str, ...] | None = None):
        if epochs < 1 or test_episodes < 0 or checkpoint_every < 1:
            raise ValueError(f"epochs={epochs} (>= 1), test_episodes={test_episodes} (>= 0), "
                             f"checkpoint_every={checkpoint_every} (>= 1): a value is out of range")
        self.slots, self.method, self.buffer = slots, method, buffer
        self.make_pi, self.feature_set = make_pi, feature_set
        self.protocol, self.epochs, self.max_actions, self.seed = protocol, epochs, max_actions, seed
        self.test_episodes, self.test_seed_offset = test_episodes, test_seed_offset
        self.run_dir, self.checkpoint_every, self.meta = Path(run_dir), checkpoint_every, meta
        self.on_episode = on_episode
        tp = method.test_policy
        self.policies = {"llftc": ["llftc", "pi_theta", "pi"], "pi": ["pi"], "random": ["random"]}[tp]
        self.main_policy = tp
        self.schedule = build_schedule(len(slots), protocol, epochs, self.policies, test_episodes,
                                       method.learns, every_cycle)
        self.cursor = 0
        self.episodes: list[dict] = []
        self.train_episode = 0
        self.method_stats: dict[str, float] = {}
        self.wall_time = 0.0
        self.video_dir = None if video_dir is None else Path(video_dir)
        self.video_policies = (tp,) if video_policies is None else tuple(video_policies)
        self.stop_requested: str | None = None
        #: wall seconds of each save() of this process, and the last checkpoint's size in bytes
        self.checkpoint_times: list[float] = []
        self.checkpoint_bytes = 0
        #: steps done at the last checkpoint written or loaded (0: none yet)
        self.saved_cursor = 0

    # ------------------------------------------------------------------ one step
    def _actor(self, policy: str, rng: np.random.Generator):
        if policy == "llftc":
            return LLfTCActor(self.make_pi(), rng, self.method.net, self.feature_set)
        if policy == "pi_theta":
            return GreedyActor(self.method.net, self.feature_set)
        if policy == "pi":
            return PiActor(self.make_pi(), rng)
        if policy == "random":
            return RandomActor(self.method.sample_action)
        raise ValueError(f"unknown test policy {policy!r}")

    def _record(self, step: dict, seed: int, res: EpisodeResult, policy: str) -> dict:
        slot = self.slots[step["task"]]
        return {"task": step["task"], "scene": slot.scene, "epoch": step.get("epoch"), "phase": step["kind"],
                "policy": policy, "after_task": step.get("row"), "seed": seed, "success": res.success,
                "actions": res.actions, "failed_actions": res.failed_actions, "chosen_by": res.chosen_by,
                "wall_time": round(res.wall_time, 4), "reason": res.reason}

    def _train(self, step: dict) -> dict:
        k, e = step["task"], step["epoch"]
        slot = self.slots[k]
        if step["first"]:
            self.method.before_task(k, self.buffer)
        seed = self.seed * TRAIN_SEED_BASE + self.train_episode
        rng = np.random.default_rng([self.seed, self.train_episode, 1])
        res = run_episode(slot.env, ExploreActor(self.make_pi(), rng), seed, self.max_actions,
                          self.feature_set, keep_pairs=True, on_step=lambda env, n: simulator_fault(env))
        pairs = erase_loops(res.pairs) if res.success else []
        if pairs:
            n = len(pairs)
            self.buffer.extend(TensorDict({
                "features": torch.stack([p[0] for p in pairs]),
                "action": torch.tensor([p[1] for p in pairs], dtype=torch.int64),
                "object": torch.tensor([p[2] for p in pairs], dtype=torch.int64),
                "B": torch.tensor([p[3] for p in pairs], dtype=torch.float32),
                "task": torch.full((n,), k, dtype=torch.int64),
                "epoch": torch.full((n,), e, dtype=torch.int64),
                "episode": torch.full((n,), self.train_episode, dtype=torch.int64),
            }, batch_size=[n]))
        self.buffer.shrink()
        stats = self.method.update(k, self.buffer)
        for key in ("projections", "fallbacks"):
            if key in stats:
                self.method_stats[key] = self.method_stats.get(key, 0.0) + float(stats[key])
        if step["last"]:
            self.method.after_task(k, self.buffer)
        self.train_episode += 1
        rec = self._record(step, seed, res, "pi")
        rec["loss"] = stats.get("loss")
        rec["buffer_size"] = len(self.buffer)
        return rec

    def _test(self, step: dict) -> dict:
        j, p, i = step["task"], step["policy"], step["i"]
        seed = self.seed * TRAIN_SEED_BASE + self.test_seed_offset + j * 1000 + i
        rng = np.random.default_rng([self.seed, j, i, 2])
        video = None
        if self.video_dir is not None and p in self.video_policies:
            video = EpisodeVideo(HeadCamera(self.slots[j].env), self.video_dir / self.video_name(step))

        def on_step(env: LLfTCEnv, n: int) -> str | None:
            if video is not None:
                video.on_step(env, n)
            return simulator_fault(env)

        res = run_episode(self.slots[j].env, self._actor(p, rng), seed, self.max_actions, self.feature_set,
                          on_step=on_step)
        if video is not None:
            video.write()
        return self._record(step, seed, res, p)

    def video_name(self, step: dict) -> str:
        """``<row>-<scene>-<policy>[-<i>].mp4`` of a test step (the task number is added to
        the scene when a scene occurs twice in the task order)."""
        j = step["task"]
        scene = self.slots[j].scene
        if sum(s.scene == scene for s in self.slots) > 1:
            scene = f"{scene}{j + 1}"
        i = f"-{step['i']}" if self.test_episodes > 1 else ""
        return f"{step['row']}-{scene}-{step['policy']}{i}.mp4"

    def request_stop(self, why: str) -> None:
        """Stop after the step in progress (with a checkpoint): :meth:`run` then raises
        :class:`RunInterrupted`. Safe to call from a signal handler."""
        self.stop_requested = why

    def run(self, stop_after: int | None = None) -> dict:
        """Work off the schedule from the cursor; returns the results dict.

        ``stop_after`` steps (tests of resuming), or a :meth:`request_stop`, raises
        :class:`RunInterrupted` after the checkpoint that follows the step in progress.
        """
        done_now = 0
        total = len(self.schedule)
        if self.cursor >= total:  # resumed from the last step's checkpoint: its results file may lag
            self.save()
        while self.cursor < total:
            t0 = time.perf_counter()
            step = self.schedule[self.cursor]
            rec = self._train(step) if step["kind"] == "train" else self._test(step)
            self.episodes.append(rec)
            self.cursor += 1
            done_now += 1
            self.wall_time += time.perf_counter() - t0
            if self.on_episode is not None:
                self.on_episode(rec, self.cursor, total)
            if self.cursor % self.checkpoint_every == 0 or self.cursor == total:
                self.save()
            if self.cursor < total and (self.stop_requested or (stop_after is not None and done_now >= stop_after)):
                if self.cursor % self.checkpoint_every != 0:
                    self.save()
                raise RunInterrupted(f"stopped after step {self.cursor} of {total}"
                                     + (f" ({self.stop_requested})" if self.stop_requested else ""))
        return self.results()

    # ------------------------------------------------------------------ results
    def rows(self) -> list[str]:
        keys: list[str] = []
        for s in self.schedule:
            if s["kind"] == "test" and s["row"] not in keys:
                keys.append(s["row"])
        return keys

    def matrices(self, policy: str) -> tuple[list[list[float | None]], list[list[float | None]], dict]:
        """(R, A, extra rows) of ``policy`` from the test episodes so far; R and A have the
        rows 0..T of the first pass (None where not yet tested)."""
        T = len(self.slots)
        by: dict[tuple[str, int], list[dict]] = {}
        for rec in self.episodes:
            if rec["phase"] == "test" and rec["policy"] == policy:
                by.setdefault((rec["after_task"], rec["task"]), []).append(rec)
        if policy in ("pi", "random"):  # tested once, the same in every row
            for row in [*map(str, range(T + 1)), *self.rows()]:
                for j in range(T):
                    if ("0", j) in by:
                        by.setdefault((row, j), by[("0", j)])

        def cell(row: str, j: int):
            recs = by.get((row, j))
            if not recs:
                return None, None
            return (sum(r["success"] for r in recs) / len(recs),
                    sum(r["actions"] if r["success"] else self.max_actions for r in recs) / len(recs))

        R = [[cell(str(r), j)[0] for j in range(T)] for r in range(T + 1)]
        A = [[cell(str(r), j)[1] for j in range(T)] for r in range(T + 1)]
        extra = {row: {"success": [cell(row, j)[0] for j in range(T)], "actions": [cell(row, j)[1] for j in range(T)]}
                 for row in self.rows() if not row.isdigit()}
        extra.setdefault("final", {"success": R[T], "actions": A[T]})  # no later row: the last of the pass
        return R, A, extra

    def results(self) -> dict:
        finished = self.cursor >= len(self.schedule)
        policies = {}
        for p in self.policies:
            R, A, extra = self.matrices(p)
            policies[p] = {"success": R, "actions": A, **extra}
        metrics_by_policy = {}
        if finished:
            pi_final = policies.get("pi", {}).get("actions")
            for p, m in policies.items():
                if p == "pi" and self.main_policy != "pi":
                    continue
                metrics_by_policy[p] = all_metrics(np.array(m["success"], dtype=float),
                                                   np.array(m["actions"], dtype=float),
                                                   None if pi_final is None else np.array(pi_final, dtype=float))
        cycles = cycle_matrices(policies, len(self.slots), self.epochs) if finished and self.protocol == "cyclic" else {}
        main = policies[self.main_policy]
        out = dict(self.meta)
        out.update({
            "status": "finished" if finished else "running",
            "progress": {"steps_done": self.cursor, "steps_total": len(self.schedule)},
            "episodes": self.episodes,
            "matrices": {"success": main["success"], "actions": main["actions"]},
            "policies": policies,
            "metrics": metrics_by_policy.get(self.main_policy, {}),
            "metrics_by_policy": metrics_by_policy,
            "cycle_metrics": {p: cycle_metrics(c["success"], c["actions"]) for p, c in cycles.items()},
            "wall_time_s": round(self.wall_time, 2),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
            "method_stats": self.method_stats,
        })
        return _json_safe(out)

    # ------------------------------------------------------------------ checkpoints
    @property
    def checkpoint_path(self) -> Path:
        return self.run_dir / "checkpoint.pt"

    def save(self) -> None:
        """Write ``checkpoint.pt`` and ``results.json`` (each atomically) for the steps done."""
        t0 = time.perf_counter()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        state = {"cursor": self.cursor, "episodes": self.episodes, "train_episode": self.train_episode,
                 "method": self.method.state_dict(), "buffer": self.buffer.state_dict(),
                 "method_stats": self.method_stats, "wall_time": self.wall_time,
                 "config_hash": self.meta.get("config_hash"), "schedule_len": len(self.schedule)}
        atomic_write(self.checkpoint_path, lambda p: torch.save(state, p))
        results = self.results()
        atomic_write(self.run_dir / "results.json", lambda p: p.write_text(json.dumps(results, indent=1)))
        self.checkpoint_times.append(time.perf_counter() - t0)
        self.checkpoint_bytes = self.checkpoint_path.stat().st_size
        self.saved_cursor = self.cursor

    def resume(self) -> None:
        """Load the last checkpoint of ``run_dir``; the next :meth:`run` continues there."""
        state = torch.load(self.checkpoint_path, weights_only=False)
        if state.get("config_hash") != self.meta.get("config_hash") or state["schedule_len"] != len(self.schedule):
            raise ValueError(f"{self.run_dir}: its checkpoint is of config {state.get('config_hash')}, this run's "
                             f"config is {self.meta.get('config_hash')}; resume with the same config "
                             f"(see {self.run_dir / 'results.json'}: 'config') or start a new run")
        self.cursor, self.episodes = state["cursor"], state["episodes"]
        self.train_episode, self.method_stats = state["train_episode"], state["method_stats"]
        self.wall_time = state["wall_time"]
        self.method.load_state_dict(state["method"])
        self.buffer.load_state_dict(state["buffer"])
        self.saved_cursor = self.cursor
