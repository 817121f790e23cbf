"""Where one real run's wall time goes: episodes against the PhysX time inside them.

    python benchmarks/suite_cost.py [--suite NAME | --config YAML] [--method NAME] [--epochs N] [--breakdown] [RUN FLAG ...]

Runs one benchmark run in this process, exactly as ``python -m llftc_bench.run`` with the
same flags runs it (``llftc_bench.cli.run.main``), and prints:

- the run's wall time (``main`` from start to end: scene builds, episodes, learning updates,
  checkpoints, logs) and the share of it outside episodes, split into scene builds,
  learning updates, checkpoints and the rest (bookkeeping, logging, the final tables);
- the episodes' wall time (each ``run_episode`` call of the trainer, from the reset to the
  last action), their count and their actions;
- the PhysX time inside the episodes: every ``step()``, ``raycast()`` and ``get_contacts()``
  of SAPIEN's CPU PhysX system (``sapien.physx.PhysxCpuSystem``, the scene's ``px``: the
  drive's substeps and contact checks, perception's ray casts), each call timed;
- the ratio episodes / PhysX (the performance issue's goal: <= 1.5), ms per action (and the
  PhysX part of it);
- the process's peak resident memory (``resource.getrusage(RUSAGE_SELF).ru_maxrss``), which
  includes importing torch, TorchRL, SAPIEN and ManiSkill;
- with ``--breakdown``, where the episodes' time goes (:data:`BREAKDOWN`): LLfTC's Eq. 4
  choice, pi's and pi_theta's proposals, the actions (the executor's verbs, perception, the
  observation extras and their lidar), features, snapshots and restores, the escape-loop keys
  and the fault checks, each as seconds, ms per action and share of the episodes' time. The
  lines are inclusive and nest (a choice contains the actions it simulates); the timers add
  about a microsecond per call.

The timers wrap the methods for the duration of the run and call the originals with the same
arguments: no result changes (``tests/test_suite_cost.py`` compares the result file with a
plain run's). Times are wall clock: on a loaded machine they measure the load too, so the
load average is printed with them.

Flags: ``--suite`` / ``--config`` pick the preset (neither: ``--suite goals``, the ``make
bench`` default); ``--method`` (default: the preset's, with no preset flag ``gem``) and
``--epochs`` (default: the preset's, with no preset flag 2) as in ``llftc_bench.run``; any
other flag goes to the run unchanged (``--env.max-actions 80``, ``--seed 1``, ...). Without
``--output`` the run writes to a temporary folder, removed afterwards; without ``--wandb``
it runs with ``--wandb disabled`` (wandb's own process is not this process's cost).
Exit status: the run's when it is not 0 (nothing is printed then but its error).
"""
from __future__ import annotations

import argparse
import contextlib
import io
import os
import resource
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterator

#: the PhysX system methods timed (steps and scene queries)
PHYSX_METHODS = ("step", "raycast", "get_contacts")
#: the goal of the performance issue for episodes / PhysX
GOAL = 1.5
#: ``--breakdown``'s lines: label -> (module, owner in it or None for a module function, name)
#: for each place it is timed (a module function is timed where it is looked up when called)
BREAKDOWN = {
    "Eq. 4 choice (LLfTCActor.choose)": [("llftc_bench.agents.lookahead", "LLfTCActor", "choose")],
    "pi's proposals (ExploreActor.propose)": [("llftc_bench.agents.actors", "ExploreActor", "propose")],
    "pi_theta's proposals (GreedyActor.propose)": [("llftc_bench.agents.actors", "GreedyActor", "propose")],
    "actions (LLfTCEnv.step_action)": [("llftc_bench.env.llftc_env", "LLfTCEnv", "step_action")],
    "  the executor's verbs (execute)": [("llftc_bench.sim.robot.executor", "ActionExecutor", "execute")],
    "  perception (Perception.read)": [("llftc_bench.sim.perception", "Perception", "read")],
    "  observation extras (Observer.extend)": [("llftc_bench.env.observation", "Observer", "extend")],
    "    lidar ranges (ray_ranges)": [("llftc_bench.env.observation", None, "ray_ranges")],
    "TorchRL env.step path (_torchrl_step)": [("llftc_bench.agents.rollout", None, "_torchrl_step")],
    "features": [("llftc_bench.agents.rollout", None, "features"), ("llftc_bench.agents.actors", None, "features")],
    "snapshots (LLfTCEnv.snapshot)": [("llftc_bench.env.llftc_env", "LLfTCEnv", "snapshot")],
    "restores (LLfTCEnv.restore)": [("llftc_bench.env.llftc_env", "LLfTCEnv", "restore")],
    "escape-loop keys (decision_key)": [("llftc_bench.agents.actors", "GreedyActor", "decision_key")],
    "fault checks (simulator_fault)": [("llftc_bench.protocol.trainer", None, "simulator_fault")],
}


class Clock:
    """Seconds and calls per name; ``episode_depth`` > 0 while an episode runs."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self.episode_depth = 0
        self.actions = 0

    def add(self, name: str, dt: float) -> None:
        self.seconds[name] = self.seconds.get(name, 0.0) + dt
        self.calls[name] = self.calls.get(name, 0) + 1

    def s(self, name: str) -> float:
        return self.seconds.get(name, 0.0)


def _wrap(owner, name: str, make: Callable[[Callable], Callable]) -> Callable[[], None]:
    """Replace ``owner.name`` by ``make(original)``; returns the function that puts it back
    (deleting the attribute where it was inherited rather than defined on ``owner``)."""
    own = name in vars(owner)
    original = vars(owner)[name] if own else None
    setattr(owner, name, make(getattr(owner, name)))

    def undo() -> None:
        if own:
            setattr(owner, name, original)
        else:
            delattr(owner, name)
    return undo


@contextlib.contextmanager
def timed_run(clock: Clock, breakdown: bool = False) -> Iterator[None]:
    """The timers, installed for the block: PhysX calls (split in and outside episodes),
    the trainer's episodes (and their actions), scene builds, learning updates, checkpoints;
    with ``breakdown``, the places of :data:`BREAKDOWN` too."""
    import importlib

    import sapien.physx

    from llftc_bench.env.llftc_env import LLfTCEnv
    from llftc_bench.methods.base import Method
    from llftc_bench.outputs.checkpoint import Checkpoints
    from llftc_bench.protocol import trainer

    perf = time.perf_counter

    def physx(name: str):
        def make(real):
            def timed(self, *a, **k):
                t = perf()
                try:
                    return real(self, *a, **k)
                finally:
                    clock.add(f"physx {name} {'in' if clock.episode_depth else 'out'}", perf() - t)
            return timed
        return make

    def episode(real):
        def timed(*a, **k):
            clock.episode_depth += 1
            t = perf()
            try:
                res = real(*a, **k)
            finally:
                clock.episode_depth -= 1
            if clock.episode_depth == 0:
                clock.add("episodes", perf() - t)
                clock.actions += res.actions
            return res
        return timed

    def plain(name: str):
        def make(real):
            def timed(*a, **k):
                t = perf()
                try:
                    return real(*a, **k)
                finally:
                    clock.add(name, perf() - t)
            return timed
        return make

    undo = [_wrap(sapien.physx.PhysxCpuSystem, m, physx(m)) for m in PHYSX_METHODS]
    undo += [_wrap(trainer, "run_episode", episode), _wrap(LLfTCEnv, "__init__", plain("scene builds")),
             _wrap(Method, "update", plain("updates")), _wrap(Checkpoints, "save", plain("checkpoints"))]
    for label, places in BREAKDOWN.items() if breakdown else ():
        for module, owner, name in places:
            mod = importlib.import_module(module)
            undo.append(_wrap(getattr(mod, owner) if owner else mod, name, plain(label)))
    try:
        yield
    finally:
        for u in reversed(undo):
            u()


def run_argv(args: argparse.Namespace, rest: list[str], output: str | None) -> list[str]:
    """The flags of ``llftc_bench.run`` for ``args`` and the passed-through ``rest``."""
    argv = []
    if args.config is None and args.suite is None:
        args.suite = "goals"
        args.method = args.method or "gem"
        args.epochs = 2 if args.epochs is None else args.epochs
    argv += ["--suite", args.suite] if args.suite is not None else []
    argv += ["--config", args.config] if args.config is not None else []
    argv += ["--method", args.method] if args.method is not None else []
    argv += ["--epochs", str(args.epochs)] if args.epochs is not None else []
    given = {a.split("=", 1)[0] for a in rest}
    if "--wandb" not in given:
        argv += ["--wandb", "disabled"]
    if output is not None:
        argv += ["--output", output]
    return argv + rest


def report(clock: Clock, wall: float, what: str) -> str:
    """The printed figures (labels stable: the test reads them)."""
    episodes = clock.s("episodes")
    n_episodes = clock.calls.get("episodes", 0)
    px_in = {m: clock.s(f"physx {m} in") for m in PHYSX_METHODS}
    px_calls = {m: clock.calls.get(f"physx {m} in", 0) for m in PHYSX_METHODS}
    physx = sum(px_in.values())
    physx_out = sum(clock.s(f"physx {m} out") for m in PHYSX_METHODS)
    outside = wall - episodes
    parts = {k: clock.s(k) for k in ("scene builds", "updates", "checkpoints")}
    rest = outside - sum(parts.values())
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    acts = max(clock.actions, 1)
    pct = (lambda x: 100 * x / wall) if wall > 0 else (lambda x: 0.0)
    lines = [
        f"suite_cost: {what}",
        f"load average {os.getloadavg()[0]:.2f} (1 min) at the end; wall clock; one process",
        f"run wall time            {wall:9.3f} s",
        f"episodes                 {episodes:9.3f} s  {pct(episodes):5.1f} %  ({n_episodes} episodes, "
        f"{clock.actions} actions)",
        f"outside episodes         {outside:9.3f} s  {pct(outside):5.1f} %",
        *(f"  {k:22s} {v:9.3f} s  {pct(v):5.1f} %" for k, v in parts.items()),
        f"  {'the rest':22s} {rest:9.3f} s  {pct(rest):5.1f} %  (bookkeeping, logging, tables)",
        f"PhysX in episodes        {physx:9.3f} s  "
        + ", ".join(f"{m} {px_in[m]:.3f} s in {px_calls[m]} calls" for m in PHYSX_METHODS),
        f"PhysX outside episodes   {physx_out:9.3f} s",
        f"episodes / PhysX         {episodes / physx if physx > 0 else float('inf'):9.2f} x  (goal <= {GOAL})",
        f"ms per action            {1e3 * episodes / acts:9.3f}    (PhysX {1e3 * physx / acts:.3f})",
        f"peak memory              {peak:9.0f} MB (getrusage ru_maxrss)",
    ]
    if any(label in clock.seconds for label in BREAKDOWN):
        lines.append("breakdown of the episodes (inclusive wall time; indented lines are inside the line above)")
        share = (lambda x: 100 * x / episodes) if episodes > 0 else (lambda x: 0.0)
        lines += [f"  {label:44s} {clock.s(label):9.3f} s  {1e3 * clock.s(label) / acts:7.3f} ms/action  "
                  f"{share(clock.s(label)):5.1f} %  ({clock.calls.get(label, 0)} calls)" for label in BREAKDOWN]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 epilog="other flags go to llftc_bench.run unchanged")
    ap.add_argument("--suite", default=None, help="a suite of configs/suites/ (neither --suite nor --config: goals)")
    ap.add_argument("--config", default=None, help="a preset YAML (configs/smoke.yaml, ...)")
    ap.add_argument("--method", default=None, help="the run's method (default: the preset's)")
    ap.add_argument("--epochs", type=int, default=None, help="epochs (default: the preset's)")
    ap.add_argument("--breakdown", action="store_true", help="also time where the episodes' time goes")
    args, rest = ap.parse_known_args(sys.argv[1:] if argv is None else argv)
    given = {a.split("=", 1)[0] for a in rest}
    tmp = None if "--output" in given else tempfile.mkdtemp(prefix="suite_cost_")
    flags = run_argv(args, rest, tmp)

    from llftc_bench.cli import run as run_cli

    clock = Clock()
    out = io.StringIO()
    try:
        with timed_run(clock, args.breakdown), contextlib.redirect_stdout(out):
            t0 = time.perf_counter()
            rc = run_cli.main(flags)
            wall = time.perf_counter() - t0
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    if rc != 0:
        print(f"suite_cost: the run failed with exit status {rc} (flags: {' '.join(flags)})", file=sys.stderr)
        return rc
    shown = [f for f in flags if f != tmp and not (tmp and f == "--output")]
    print(report(clock, wall, " ".join(shown)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
