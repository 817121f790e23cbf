"""``python -m llftc_bench.tune``: choose a method's hyperparameters on validation seeds.

    python -m llftc_bench.tune --config configs/default.yaml --method ewc --param ewc.lambda \\
        --values 1,10,100,1000 --seeds 1000,1001 --output tuning/ewc

runs ``--method`` with ``--param`` set to each of ``--values`` on each of ``--seeds`` (the
preset's scenes, tasks and protocol, or ``--protocol``), scores each value by the mean over
the seeds of pi_theta's summary ACC (``metrics_by_policy.pi_theta.acc`` of ``results.json``:
pi_theta alone, where what a method keeps or forgets shows), prints a table (value, ACC
mean, ACC per seed, the lowest task accuracy, seeds) and the chosen value, the argmax of the
mean (a tie goes to the value listed first; a value whose ACC is undefined on some seed is
not chosen), and writes all of it to ``OUTPUT/tune-<method>-<param>.json``.

Several ``--param NAME --values V1,V2`` pairs tune those names together over the grid of their
values (every combination, the first name varying slowest); the file is then
``OUTPUT/tune-<method>-<name1>+<name2>....json``, its ``param`` the list of names and each
value a mapping name -> value. ``--task-floor F`` chooses only among values under which every
task's final pi_theta accuracy (the mean over the seeds of the last test row) is at least F,
a requirement such as "single-task pi_theta reaches 0.5 on each task".

The seeds must be validation seeds (:mod:`llftc_bench.protocol.seeds`: run seeds >= 1000);
a test seed is refused before anything runs (exit status 2), since choosing a value on the
seeds the results are reported on would choose it on the numbers it is judged by.

It is a sweep (:mod:`llftc_bench.cli.compare`) of one method, one task order, one protocol
and one ``flags`` entry per value: the runs are named as ``llftc_bench.run`` names them
(each value has its own config hash), finished runs are skipped, interrupted ones resumed,
and each run's ``results.json`` is in ``OUTPUT/<run name>/``. Exit status 0 when a value was
chosen; 1 when a run failed or no value has an ACC on every seed; 2 for bad arguments.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.experiments.drive import drive, plan
from llftc_bench.experiments.launchers import LocalLauncher
from llftc_bench.experiments.tuning import TuneError, choose, eligible, grid, scored_rows, shown, table
from llftc_bench.protocol.results import json_safe
from llftc_bench.protocol.seeds import VALIDATION_SEEDS_START

__all__ = ["PROG", "TuneError", "choose", "eligible", "grid", "main"]

PROG = "python -m llftc_bench.tune"


def _ints(text: str, flag: str) -> list[int]:
    try:
        out = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise TuneError(f"{flag} {text!r}: expected comma-separated integers, e.g. {flag} "
                        f"{VALIDATION_SEEDS_START},{VALIDATION_SEEDS_START + 1}") from None
    if not out or len(set(out)) != len(out):
        raise TuneError(f"{flag} {text!r}: expected at least one seed, each listed once")
    return out


def _values(text: str) -> list[str]:
    out = [s.strip() for s in text.split(",") if s.strip()]
    if not out or len(set(out)) != len(out):
        raise TuneError(f"--values {text!r}: expected at least one value, each listed once, e.g. --values 1,10,100")
    return out


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Choose a method's hyperparameter by pi_theta's ACC on "
                                f"validation seeds (run seeds >= {VALIDATION_SEEDS_START}).")
    p.add_argument("--config", required=True, help="the preset every run starts from, e.g. configs/default.yaml")
    p.add_argument("--method", required=True, help="the learning rule, e.g. ewc")
    p.add_argument("--param", required=True, action="append",
                   help="the dotted config name to tune, e.g. ewc.lambda; repeated (each with its --values): the grid")
    p.add_argument("--values", required=True, action="append", help="comma-separated values, e.g. 1,10,100,1000")
    p.add_argument("--seeds", required=True,
                   help=f"comma-separated validation run seeds (>= {VALIDATION_SEEDS_START}), e.g. 1000,1001")
    p.add_argument("--output", required=True, type=Path, help="folder of the run folders and the tune-*.json")
    p.add_argument("--task-floor", type=float, default=None,
                   help="choose only values under which every task's final pi_theta accuracy (mean over the seeds) "
                        "is at least this, e.g. 0.5")
    p.add_argument("--protocol", default=None, help="cyclic or sequential (default: the preset's)")
    p.add_argument("--workers", type=int, default=None, help="runs at once (default: os.cpu_count())")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)

    def fail(msg: str) -> int:
        print(f"llftc_bench.tune: error: {msg}", file=sys.stderr)
        return 2

    if args.workers is not None and args.workers < 1:
        return fail(f"--workers {args.workers}: expected at least 1")
    if args.task_floor is not None and not 0 <= args.task_floor <= 1:
        return fail(f"--task-floor {args.task_floor}: expected an accuracy between 0 and 1, e.g. 0.5")
    try:
        seeds = _ints(args.seeds, "--seeds")
        values = [_values(v) for v in args.values]
        runs = grid(args.config, args.method, args.param, values, seeds, args.protocol)
    except TuneError as e:
        return fail(str(e))
    output = args.output.resolve()
    jobs = [plan(spec, output) for _, specs in runs for spec in specs]
    todo = [j for j in jobs if j.action != "skip"]
    params = args.param
    param = params[0] if len(params) == 1 else "+".join(params)
    print(f"tune {args.method} {param} over {values[0] if len(params) == 1 else values} on seeds {seeds}: {len(jobs)} runs in {output}, "
          f"{len(jobs) - len(todo)} finished (skipped)", flush=True)
    failed = []
    if todo:
        workers = args.workers or os.cpu_count() or 1
        launcher = LocalLauncher(workers)
        try:
            failed = drive(launcher, todo, workers, lambda m: print(m, flush=True))
        finally:
            launcher.close()
    if failed:
        print("failed runs (see each log.txt; run the same command again to retry them):\n"
              + "\n".join(f"  {j.spec.name}: {j.log}" for j in failed), flush=True)
        return 1
    rows = scored_rows(runs, params, output)
    best = choose([r["acc_mean"] if eligible(r["task_acc"], args.task_floor) else math.nan for r in rows])
    print(table(rows, seeds, best))
    record = {"method": args.method, "param": params[0] if len(params) == 1 else list(params), "config": args.config,
              "protocol": runs[0][1][0].protocol, "seeds": seeds,
              "score": "mean over seeds of metrics_by_policy.pi_theta.acc (pi_theta's summary ACC)",
              "task_acc": "per task, the mean over seeds of pi_theta's final accuracy (the last test row)",
              "task_floor": args.task_floor, "values": rows, "chosen": None if best is None else rows[best]["value"]}
    path = output / f"tune-{args.method}-{param}.json"
    output.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(json_safe(record), indent=2, allow_nan=False) + "\n")  # an undefined ACC: null
    if best is None:
        floor = "" if args.task_floor is None else f" and every task's final accuracy >= {args.task_floor}"
        print(f"no value has a defined pi_theta ACC on every seed{floor}; nothing chosen ({path})")
        return 1
    print(f"chosen: {param} = {shown(rows[best]['value'])} (pi_theta ACC {rows[best]['acc_mean']:.4f}); "
          f"written to {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
