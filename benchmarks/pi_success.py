"""No dead tasks: the initial policy pi's training-episode success per task of each suite.

    python benchmarks/pi_success.py                       # every suite, 10 episodes per task
    python benchmarks/pi_success.py --suite goals --episodes 20

Each task's episodes are the trainer's training episodes of the suite's preset (its env
settings, ``env.train_start``, ``env.max_actions``, pi, the run seed's episode seeds and
generators; episode numbers 0..N-1 of each task). A task is dead when pi succeeds in at
most half of them: the trainer's buffer then gets few successful pairs. Prints one line
per task: the success rate, the mean actions of all episodes and of the successful ones.
"""
from __future__ import annotations

import llftc_bench  # noqa: F401  (first: its import pins the CPU before torch and numpy load)

# isort: split
import argparse
import sys

import numpy as np

from llftc_bench.agents.actors import ExploreActor
from llftc_bench.agents.rollout import run_episode
from llftc_bench.config import load_preset
from llftc_bench.config.presets import suite_preset, suites
from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.llftc.registry import INITIAL_POLICIES
from llftc_bench.protocol.trainer import TRAIN_SEED_BASE


def pi_success(suite: str, episodes: int) -> list[tuple[str, str, float, float, float]]:
    cfg = load_preset(suite_preset(suite))
    e = cfg.env
    rows = []
    for scene, task in dict.fromkeys(zip(cfg.scenes, cfg.tasks, strict=True)):
        env = LLfTCEnv(scene, task, navigation=e.navigation, grasp=e.grasp, max_actions=e.max_actions, seed=cfg.seed,
                       move_step=e.move_step, rotate_degrees=e.rotate_degrees, look_degrees=e.look_degrees,
                       visibility_distance=e.visibility_distance, interaction_distance=e.interaction_distance)
        results = []
        for i in range(episodes):
            rng = np.random.default_rng([cfg.seed, i, 1])
            results.append(run_episode(env, ExploreActor(INITIAL_POLICIES[cfg.policy.initial](), rng),
                                       cfg.seed * TRAIN_SEED_BASE + i, e.max_actions, "default", start=e.train_start))
        env.close()
        ok = [r.actions for r in results if r.success]
        rows.append((scene, task, len(ok) / episodes, float(np.mean([r.actions for r in results])),
                     float(np.mean(ok)) if ok else float("nan")))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", choices=suites(), action="append", help="a suite (repeatable); default: every suite")
    ap.add_argument("--episodes", type=int, default=10, help="training episodes per task (default 10)")
    args = ap.parse_args(argv)
    dead = 0
    for suite in args.suite or suites():
        for scene, task, rate, mean, mean_ok in pi_success(suite, args.episodes):
            dead += rate <= 0.5
            print(f"{suite:6s} {scene:18s} {task:26s} success {rate:.2f}  actions {mean:6.1f}  "
                  f"(successful {mean_ok:5.1f}){'  DEAD' if rate <= 0.5 else ''}", flush=True)
    return 1 if dead else 0


if __name__ == "__main__":
    sys.exit(main())
