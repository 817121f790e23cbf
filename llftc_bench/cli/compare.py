"""``python -m llftc_bench.compare SWEEP.yaml``: run a sweep of benchmark runs, then the leaderboard.

A sweep file (``baselines/reference.yaml`` is the reference comparison,
``baselines/smoke.yaml`` a 4-run one for tests) lists::

    preset: configs/default.yaml      # the preset every run starts from
    methods: [gem, finetune]          # names in llftc_bench.methods.METHODS, or module.path:ClassName
    seeds: [0, 1, 2]
    protocols: [cyclic, sequential]
    orders:                           # task orders by name: scenes, and optionally tasks; left
      default: {scenes: [kitchen, living], tasks: [pickup_apple, pickup_apple]}   # out: the
      reversed: {scenes: [living, kitchen]}   # preset's orders: section (a suite's); tasks left out: the preset's
    flags: {wandb: disabled, policy.lr: 0.01}  # optional: config values passed to every run
    suite: rooms                      # optional: the suite it measures (its leaderboard gets the
                                      # suite's learnability gates, llftc_bench.analysis.gates)
    variants:                         # optional: more runs, some methods with their own flags
      reservoir: {methods: [er], flags: {buffer.selection: reservoir}, seeds: [0, 1]}
                                      # flags over the sweep's; seeds default to the sweep's

``python -m llftc_bench.compare --suite SUITE --methods M,... [--seeds S,...] [--protocols P,...]``
needs no sweep file: SUITE is a shipped suite's name or a suite file's path (``.yaml``, anywhere),
and the sweep is :func:`~llftc_bench.experiments.sweep.suite_sweep`'s, the preset's ``orders:`` run as
the preset is (a suite is one file: settings, orders and gates).

A sweep expands to one run per (method, seed, order, protocol), plus each variant's on the sweep's
orders and protocols, each the command line
``python -m llftc_bench.run --config PRESET --method M --protocol P --seed S --scenes ...
[--tasks ...] [flags] --output OUT --run-name NAME``. NAME is the runner's own default
(``llftc_bench.experiments.runs.run_name``: ``<method>-<protocol>-s<seed>-<config_hash>-o<order id>``), so a run made
by hand with the same flags lands in the same folder, and a changed preset or flag makes new
names instead of silently reusing old results. Every run is validated before any is
launched (a typo fails the sweep at once, listing every problem, exit status 2).
A run counts as done when it exits 0 and its ``results.json`` says ``finished``, or when it
exits 3 and says ``diverged`` (its training loss went past ``policy.max_loss``: a measured
outcome that a re-run would repeat, counted by the leaderboard and never averaged).

State of ``OUT/NAME`` decides what a run does, so a re-launched sweep only does what is
missing: ``results.json`` with status ``finished`` or ``diverged`` -> skipped; a ``checkpoint.pt`` but not
finished -> ``--resume OUT/NAME``; a ``results.json`` that is not finished and no
checkpoint -> restarted with ``--overwrite``; nothing -> a fresh run. A run that exits
non-zero is reported with the tail of its log (each run's stdout and stderr are appended
to ``OUT/NAME/log.txt``, one header line per attempt) and does not stop the others; the
sweep then exits 1. A resume that fails keeps failing on every re-launch: fix or delete
the run folder (the message says so).

Launchers: ``local`` runs one subprocess per run, at most ``--workers`` at once.
``ray`` runs each one as a Ray task (``num_cpus=1``, ``memory=`` :data:`RUN_MEMORY`,
no retries: a re-launched sweep resumes instead) that runs the same command with
subprocess on its worker, again at most ``--workers`` in flight. Without
``--ray-address`` it starts a local Ray instance bound to the loopback interface only,
with ``--workers`` CPUs (default: the machine's). With ``--ray-address`` it joins that
cluster; then OUT, the preset, this repository and the module of a ``module:Class`` method
must be at the same paths on every node (a shared filesystem), since each worker writes ``OUT/NAME`` itself and the
leaderboard is made from OUT on the driver.

At the end the leaderboard is regenerated from OUT into ``--leaderboard-out``
(``llftc_bench.cli.leaderboard.main``, with ``--suite`` when the sweep names one) and the
sweep's wall time is printed. With a ``suite:`` the defaults of OUT and ``--leaderboard-out``
are ``leaderboards/<suite>/runs`` and ``leaderboards/<suite>``, so the suites' runs and tables do
not mix with the default preset's (``leaderboards/runs``, read by the plain ``llftc_bench.leaderboard``).
"""


from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from llftc_bench.config.validate import not_a_folder
from llftc_bench.experiments.drive import Job, drive, plan
from llftc_bench.experiments.launchers import LocalLauncher, RayLauncher, import_ray, run_pythonpath
from llftc_bench.experiments.sweep import SUITE_SEEDS, Sweep, SweepError, expand, load_sweep, suite_sweep
from llftc_bench.protocol.results import DIVERGED, read_status
from llftc_bench.reports.suites import leaderboard_suites, suite_label

__all__ = ["DEFAULT_LEADERBOARD_OUT", "DEFAULT_OUTPUT", "LAUNCHERS", "main"]

DEFAULT_OUTPUT = Path("leaderboards/runs")
DEFAULT_LEADERBOARD_OUT = Path("leaderboards")
LAUNCHERS = ("local", "ray")
RAY_HINT = "pip install -e '.[ray]'"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m llftc_bench.compare",
        description="Run a sweep of llftc_bench runs (skipping finished ones, resuming "
        "interrupted ones), then regenerate the leaderboard.",
    )
    p.add_argument("sweep", type=Path, nargs="?", default=None,
                   help="sweep file, e.g. baselines/reference.yaml (or --suite instead)")
    p.add_argument("--suite", default=None,
                   help="instead of a sweep file: a suite, NAME (configs/suites/NAME.yaml) or a suite file's path "
                        "(.yaml, anywhere): --methods x --seeds x its orders: x --protocols")
    p.add_argument("--methods", default=None, help="with --suite: comma-separated methods, e.g. gem,er,finetune "
                   "(names of llftc_bench.methods.METHODS or module.path:ClassName)")
    p.add_argument("--seeds", default=None,
                   help=f"with --suite: comma-separated seeds (default: {','.join(map(str, SUITE_SEEDS))})")
    p.add_argument("--protocols", default=None,
                   help="with --suite: comma-separated protocols (default: the suite preset's protocol)")
    p.add_argument(
        "--launcher",
        choices=LAUNCHERS,
        default="local",
        help="local: a subprocess per run; ray: a Ray task per run (default: local)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="runs at once (default: os.cpu_count(); with --ray-address, the cluster's CPUs)",
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="a Ray cluster to join (OUT must then be on a shared filesystem); default: a local "
        "instance on 127.0.0.1 with --workers CPUs",
    )
    p.add_argument(
        "--output", type=Path, default=None,
        help=f"folder of the run folders (default: {DEFAULT_OUTPUT}, or {DEFAULT_LEADERBOARD_OUT}/<suite>/runs for a sweep with a suite)"
    )
    p.add_argument(
        "--leaderboard-out",
        type=Path,
        default=None,
        help=f"where the leaderboard is regenerated (default: {DEFAULT_LEADERBOARD_OUT}, or "
        f"{DEFAULT_LEADERBOARD_OUT}/<suite> for a sweep with a suite)",
    )
    p.add_argument("--dry-run", action="store_true", help="print each run's action and command; launch nothing")
    return p


def _sweep(args: argparse.Namespace) -> Sweep:
    """The sweep file's sweep, or ``--suite``'s (:func:`~llftc_bench.experiments.sweep.suite_sweep`); a
    :class:`SweepError` for both or neither, or for ``--methods``/``--seeds``/``--protocols`` without ``--suite``."""
    given = [f for f in ("methods", "seeds", "protocols") if getattr(args, f) is not None]
    if (args.sweep is None) == (args.suite is None):
        raise SweepError(["expected a sweep file or --suite NAME_OR_FILE, not " + ("both" if args.suite else "neither")
                          + "; e.g. python -m llftc_bench.compare baselines/smoke.yaml, or "
                          "python -m llftc_bench.compare --suite rooms --methods gem,finetune"])
    if args.sweep is not None:
        if given:
            raise SweepError([f"--{given[0]} goes with --suite; a sweep file lists its own {given[0]}"])
        return load_sweep(args.sweep)
    if args.methods is None:
        raise SweepError([f"--suite {args.suite}: expected --methods, e.g. --methods gem,agem,er,ewc,finetune,joint"])

    def items(flag: str) -> list[str]:
        return [x.strip() for x in getattr(args, flag).split(",")]

    seeds: list[int] = []
    for x in items("seeds") if args.seeds is not None else map(str, SUITE_SEEDS):
        try:
            seeds.append(int(x))
        except ValueError:
            raise SweepError([f"--seeds {args.seeds}: {x!r} is not an integer; expected e.g. --seeds 0,1,2"]) from None
    return suite_sweep(args.suite, items("methods"), seeds,
                       items("protocols") if args.protocols is not None else None)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point: 0 when every run finished, 1 when any failed, 2 for an invalid sweep."""
    args = _parser().parse_args(argv)

    def say(msg: str) -> None:
        print(msg, flush=True)

    if args.workers is not None and args.workers < 1:
        print(f"llftc_bench.compare: error: --workers {args.workers}: expected at least 1", file=sys.stderr)
        return 2
    ray = import_ray(local=args.ray_address is None) if args.launcher == "ray" else None
    if args.launcher == "ray" and ray is None:
        print(
            f"llftc_bench.compare: error: --launcher ray needs Ray, which is not installed (import ray failed). "
            f"Fix: {RAY_HINT}, or use --launcher local",
            file=sys.stderr,
        )
        return 2
    t0 = time.perf_counter()
    try:
        sweep = _sweep(args)
        runs = expand(sweep)
    except SweepError as e:
        print(f"llftc_bench.compare: error: {e}", file=sys.stderr)
        return 2
    if args.sweep is None:
        args.sweep = sweep.path
    label = suite_label(sweep.suite) if sweep.suite else None
    if label is not None and label in leaderboard_suites() and sweep.suite != label \
            and (args.output is None or args.leaderboard_out is None):
        print(f"llftc_bench.compare: error: suite file {sweep.suite} has the name of the shipped suite {label!r}, "
              f"whose runs are in {DEFAULT_LEADERBOARD_OUT / label}; expected another file name. Fix: rename the "
              "file, or pass --output and --leaderboard-out", file=sys.stderr)
        return 2
    if args.output is None:
        args.output = DEFAULT_LEADERBOARD_OUT / label / "runs" if label else DEFAULT_OUTPUT
    if args.leaderboard_out is None:
        args.leaderboard_out = DEFAULT_LEADERBOARD_OUT / label if label else DEFAULT_LEADERBOARD_OUT
    output = args.output.resolve()
    blocker = not_a_folder(output)
    if blocker is not None or not_a_folder(args.leaderboard_out) is not None:
        which, path = ("--output", blocker) if blocker is not None else ("--leaderboard-out",
                                                                          not_a_folder(args.leaderboard_out))
        print(f"llftc_bench.compare: error: {which}: {path} is a file, not a folder; expected a folder "
              "(created when missing). Fix: pass another path", file=sys.stderr)
        return 2
    jobs = [plan(r, output) for r in runs]
    todo = [j for j in jobs if j.action != "skip"]
    counts = {a: sum(j.action == a for j in jobs) for a in ("skip", "fresh", "resume", "restart")}
    diverged = sum(j.action == "skip" and read_status(j.run_dir) == DIVERGED for j in jobs)
    say(
        f"{args.sweep}: {len(jobs)} runs in {output}: {counts['skip']} finished (skipped), {counts['fresh']} new, "
        f"{counts['resume']} to resume, {counts['restart']} to restart"
        + (f"; {diverged} of the skipped diverged (counted by the leaderboard, not averaged)" if diverged else "")
    )
    if args.dry_run:
        for j in jobs:
            say(f"{j.action:7s} {j.spec.name}" + (f"\n        {shlex.join(j.command)}" if j.command else ""))
        return 0
    failed: list[Job] = []
    if todo:
        pythonpath = run_pythonpath(sorted({j.spec.method for j in todo}))
        if ray is not None:
            try:
                launcher: Any = RayLauncher(ray, args.ray_address, args.workers or os.cpu_count() or 1, pythonpath)
            except (RuntimeError, ConnectionError) as e:
                print(f"llftc_bench.compare: error: {e}", file=sys.stderr)
                return 2
            workers = args.workers or int(ray.cluster_resources().get("CPU", 1))
        else:
            workers = args.workers or os.cpu_count() or 1
            launcher = LocalLauncher(workers, pythonpath)
        say(f"launcher {args.launcher}, {workers} worker(s)")
        try:
            failed = drive(launcher, todo, workers, say)
        except KeyboardInterrupt:
            say("interrupted: runs save a checkpoint on Ctrl-C; run the same command again to resume them")
            raise
        finally:
            launcher.close()
    from llftc_bench.cli import leaderboard

    lb_rc = leaderboard.main(["--runs", str(output), "--out", str(args.leaderboard_out)]
                             + (["--suite", sweep.suite] if sweep.suite else []))
    wall = time.perf_counter() - t0
    say(
        f"sweep wall time: {wall:.1f} s ({len(todo)} run(s) launched with {args.launcher}, "
        f"{len(jobs) - len(todo)} skipped, {len(failed)} failed)"
    )
    if failed:
        say(
            "failed runs (see each log.txt; re-run the same command to retry them):\n"
            + "\n".join(f"  {j.spec.name}: {j.log}" for j in failed)
        )
        return 1
    return 0 if lb_rc == 0 else lb_rc


if __name__ == "__main__":
    sys.exit(main())
