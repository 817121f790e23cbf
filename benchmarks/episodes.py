"""Episode speed per policy against the cost of the physics, and a default run's peak memory.

    python benchmarks/episodes.py [--episodes 5] [--rounds 3] [--scene kitchen]
    python benchmarks/episodes.py --memory [--wandb disabled offline]

Timing mode (one process, one thread per pool by llftc_bench.pins, the default run's env settings:
teleport navigation, magic grasp, 200 actions): each round times

- the reference, a bare teleport MoveAhead (``executor.execute`` from a restored snapshot, as
  ``benchmarks/actions.py`` times it; median of 200);
- ``--episodes`` episodes of each policy, run as the trainer runs them (the simulator-fault
  check after every action): pi exploring (``keep_pairs``, B of every pair), pi test, greedy
  pi_theta (an untrained seeded MLP), LLfTC Eq. 4 (candidates simulated from a snapshot),
  random. Seeds 100000.. ; the same episodes in every round and every checkout.

Times are the process's CPU time (``time.process_time``; the machine is shared: wall time
there measures the load more than the code; ``--wall`` times wall clock instead). It prints,
per figure, the median over the rounds of ms per action and its ratio to its
reference measured in the same process (the MoveAhead; pi test's ms per action for the
LLfTC ratio), with the goal of the performance issue, then episodes per second per policy.

Memory mode: runs the default run (``python -m llftc_bench.run --method gem --output <tmp>
--overwrite --wandb <mode>``) as a child under ``/usr/bin/time -v`` and prints its
"Maximum resident set size" (without /usr/bin/time: ``getrusage(RUSAGE_CHILDREN)``), and the
run's wall time.
"""
from __future__ import annotations

import llftc_bench  # noqa: F401  (first: its import pins the CPU before torch and numpy load)

# isort: split
import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch

from llftc_bench.agents.actors import ExploreActor, GreedyActor, PiActor, RandomActor
from llftc_bench.agents.lookahead import LLfTCActor
from llftc_bench.agents.rollout import run_episode
from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.llftc.features import feature_dim
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.llftc.registry import INITIAL_POLICIES
from llftc_bench.protocol.faults import simulator_fault
from llftc_bench.sim.actions.vocabulary import Action

FEATURES = "default"
SEED0 = 100_000
#: the process's CPU time: on a shared, loaded machine wall time mostly measures the other processes
CLOCK = time.process_time
POLICIES = ("pi explore", "pi test", "pi_theta", "llftc", "random")


def move_ahead_ms(env: LLfTCEnv, repeats: int = 200) -> float:
    """Median wall time (ms) of a bare teleport MoveAhead from the kitchen's start + 2 moves."""
    env.reset(seed=0)
    env.step_action(Action.MoveAhead)
    env.step_action(Action.MoveAhead)
    snap = env.snapshot()
    times = []
    for _ in range(repeats):
        env.restore(snap)
        t = CLOCK()
        r = env.executor.execute(Action.MoveAhead)
        times.append((CLOCK() - t) * 1e3)
        assert r.success, r.reason
    return statistics.median(times)


def make_actor(policy: str, rng: np.random.Generator, net: PolicyNet, random_actor: RandomActor):
    pi = INITIAL_POLICIES["rrt"]
    if policy == "pi explore":
        return ExploreActor(pi(), rng)
    if policy == "pi test":
        return PiActor(pi(), rng)
    if policy == "pi_theta":
        return GreedyActor(net, FEATURES)
    if policy == "llftc":
        return LLfTCActor(pi(), rng, net, FEATURES)
    return random_actor


def episodes(env: LLfTCEnv, policy: str, net: PolicyNet, n: int) -> tuple[int, float]:
    """(actions, seconds) of ``n`` episodes of ``policy``."""
    fault = lambda e, k: simulator_fault(e)  # noqa: E731  (the trainer's per-action check)
    acts, t0 = 0, CLOCK()
    random_actor = RandomActor(0)
    for s in range(n):
        actor = make_actor(policy, np.random.default_rng([0, s]), net, random_actor)
        res = run_episode(env, actor, SEED0 + s, env.max_actions, FEATURES, keep_pairs=policy == "pi explore",
                          on_step=fault)
        acts += res.actions
    return acts, CLOCK() - t0


def timing(args: argparse.Namespace) -> None:
    torch.manual_seed(0)
    net = PolicyNet(feature_dim(FEATURES), hidden=(100, 100))
    env = LLfTCEnv(args.scene, navigation="teleport", grasp="magic", max_actions=200, seed=0)
    for p in POLICIES:  # warm-up: one episode each
        episodes(env, p, net, 1)
    ref, ms, eps, acts = [], {p: [] for p in POLICIES}, {p: [] for p in POLICIES}, {}
    for _ in range(args.rounds):
        ref.append(move_ahead_ms(env))
        for p in POLICIES:
            a, t = episodes(env, p, net, args.episodes)
            ms[p].append(1e3 * t / a)
            eps[p].append(args.episodes / t)
            acts[p] = a
    env.close()
    med = {p: statistics.median(v) for p, v in ms.items()}
    r = statistics.median(ref)
    clock = "wall clock" if CLOCK is time.perf_counter else "process CPU time"
    print(f"load average at the end: {os.getloadavg()[0]:.2f} (1 min); {args.rounds} rounds of "
          f"{args.episodes} episodes per policy; medians of {clock}; scene {args.scene}")
    print(f"bare teleport MoveAhead (reference): {r:.3f} ms")
    print()
    print(f"{'figure':46s} {'ms/action':>9s} {'reference':>10s} {'ratio':>6s} {'goal':>6s}")
    rows = [("pi's episodes (pi test) / bare MoveAhead", med["pi test"], r, 1.3),
            ("pi exploring (keep_pairs, B) / bare MoveAhead", med["pi explore"], r, None),
            ("pi_theta test episodes / bare MoveAhead", med["pi_theta"], r, 1.3),
            ("LLfTC test (Eq. 4) / pi's", med["llftc"], med["pi test"], 2.0),
            ("random test episodes / bare MoveAhead", med["random"], r, None)]
    for name, v, ref_v, goal in rows:
        g = f"<={goal}" if goal else "-"
        print(f"{name:46s} {v:9.3f} {ref_v:10.3f} {v / ref_v:6.2f} {g:>6s}")
    print()
    print(f"{'policy':12s} {'episodes/s':>10s} {'actions':>8s}")
    for p in POLICIES:
        print(f"{p:12s} {statistics.median(eps[p]):10.2f} {acts[p]:8d}")


def memory(args: argparse.Namespace) -> None:
    gnu_time = shutil.which("time", path="/usr/bin")
    for mode in args.wandb:
        out = tempfile.mkdtemp(prefix="episodes_mem_")
        cmd = [sys.executable, "-m", "llftc_bench.run", "--method", "gem", "--wandb", mode, "--output", out,
               "--overwrite"]
        t0 = time.perf_counter()
        if gnu_time:
            p = subprocess.run([gnu_time, "-v", *cmd], capture_output=True, text=True, cwd=out)
            m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
            peak = int(m.group(1)) / 1024 if m else float("nan")
            how = "/usr/bin/time -v"
        else:
            p = subprocess.run(cmd, capture_output=True, text=True, cwd=out)
            peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
            how = "getrusage(RUSAGE_CHILDREN)"
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            sys.exit(f"the default run failed (exit {p.returncode}):\n{p.stderr[-3000:]}")
        shutil.rmtree(out, ignore_errors=True)
        print(f"default run, wandb {mode}: peak resident memory {peak:.0f} MB ({how}), wall {wall:.1f} s (goal <= 700 MB)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=5, help="episodes per policy per round")
    ap.add_argument("--rounds", type=int, default=3, help="rounds; each figure is the median over them")
    ap.add_argument("--scene", default="kitchen")
    ap.add_argument("--memory", action="store_true", help="peak memory of the default run instead of timings")
    ap.add_argument("--wandb", nargs="+", default=["disabled", "offline"], help="wandb modes of --memory")
    ap.add_argument("--wall", action="store_true", help="time wall clock instead of the process's CPU time")
    args = ap.parse_args()
    if args.wall:
        global CLOCK
        CLOCK = time.perf_counter
    memory(args) if args.memory else timing(args)


if __name__ == "__main__":
    main()
