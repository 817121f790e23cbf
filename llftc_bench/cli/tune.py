"""``python -m llftc_bench.tune``: choose a method's hyperparameter on validation seeds.

    python -m llftc_bench.tune --config configs/default.yaml --method ewc --param ewc.lambda \\
        --values 1,10,100,1000 --seeds 1000,1001 --output tuning/ewc

runs ``--method`` with ``--param`` set to each of ``--values`` on each of ``--seeds`` (the
preset's scenes, tasks and protocol, or ``--protocol``), scores each value by the mean over
the seeds of pi_theta's summary ACC (``metrics_by_policy.pi_theta.acc`` of ``results.json``:
pi_theta alone, where what a method keeps or forgets shows), prints a table (value, ACC
mean, ACC per seed, seeds) and the chosen value, the argmax of the mean (a tie goes to the
value listed first; a value whose ACC is undefined on some seed is not chosen), and writes
all of it to ``OUTPUT/tune-<method>-<param>.json``.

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
from typing import Any

from llftc_bench.cli.compare import _drive, plan
from llftc_bench.cli.launchers import LocalLauncher
from llftc_bench.cli.sweep import MANAGED, Order, RunSpec, Sweep, SweepError, expand
from llftc_bench.protocol.results import json_safe, read_results
from llftc_bench.protocol.seeds import VALIDATION_SEEDS_START, seed_split_problems

PROG = "python -m llftc_bench.tune"


class TuneError(ValueError):
    """Bad arguments of the tuning command; the message names the value, the rule and the fix."""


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


def as_number(value: str) -> Any:
    """A value as JSON writes it best: an int or a float when it reads as one, else the string."""
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value


def choose(means: Sequence[float]) -> int | None:
    """The index of the largest finite mean, the first one on a tie; None when none is finite.
    Means within 1e-9 tie: a mean of per-seed ACCs carries float noise (0.94 and 0.72 give
    0.8300000000000001, 0.88 and 0.78 give 0.83)."""
    best = None
    for i, m in enumerate(means):
        if math.isfinite(m) and (best is None or m > means[best] + 1e-9):
            best = i
    return best


def grid(config: str, method: str, param: str, values: list[str], seeds: list[int], protocol: str | None
         ) -> list[tuple[str, list[RunSpec]]]:
    """Per value, the runs of that value (one per seed), validated like a sweep's; :class:`TuneError` on bad input."""
    from llftc_bench.config import METHOD_SECTIONS, ConfigError, parse_cli
    from llftc_bench.methods import METHODS
    from llftc_bench.protocol.plan import method_names

    problems = seed_split_problems(seeds)
    if problems:
        raise TuneError(f"--seeds: {problems[0]}" + (f" (and {len(problems) - 1} more test seed(s))"
                                                      if len(problems) > 1 else ""))
    if method not in METHODS:
        raise TuneError(f"--method {method!r}: expected a learning rule with hyperparameters to tune, one of "
                        f"{list(METHODS)}" + (" (a baseline learns nothing)" if method in method_names() else ""))
    name = param.replace("-", "_")
    if name in MANAGED or "." not in param:
        raise TuneError(f"--param {param!r}: expected a dotted config name such as ewc.lambda or policy.lr (not one "
                        f"of the names a sweep sets itself: {list(MANAGED)})")
    section = param.split(".", 1)[0].replace("-", "_")
    own = METHODS[method].config_section
    if section in METHOD_SECTIONS and section != own:
        raise TuneError(f"--param {param!r} belongs to method section {section!r}, which method {method!r} does not "
                        f"read (its section: {own!r}); a value would change nothing. Fix: tune a parameter of "
                        f"{own or 'the policy section'}" + (f", e.g. --param {own}.<field>" if own else ""))
    try:
        base = parse_cli(["--config", config, "--method", method] + (["--protocol", protocol] if protocol else []))
    except ConfigError as e:
        raise TuneError(f"--config {config}: " + "; ".join(e.problems)) from None
    order = Order("preset", tuple(base.scenes), tuple(base.tasks))
    out: list[tuple[str, list[RunSpec]]] = []
    names: dict[str, str] = {}
    for value in values:
        sweep = Sweep(path=Path(config), preset=Path(config), methods=(method,), seeds=tuple(seeds),
                      protocols=(base.protocol,), orders=(order,), flags={param: value, "wandb": "disabled"})
        try:
            runs = expand(sweep)
        except SweepError as e:
            raise TuneError(f"--param {param} = {value!r}: " + "; ".join(e.problems)) from None
        if runs[0].name in names:
            raise TuneError(f"--values: {value!r} and {names[runs[0].name]!r} give the same config (run "
                            f"{runs[0].name}); list each value once")
        names[runs[0].name] = value
        out.append((value, runs))
    return out


def _acc(run_dir: Path) -> float:
    """pi_theta's summary ACC of a finished run (NaN when undefined)."""
    v = (read_results(run_dir).metrics_by_policy.get("pi_theta") or {}).get("acc")
    return math.nan if v is None else float(v)


def table(rows: list[dict[str, Any]], seeds: list[int], chosen: int | None) -> str:
    """The printed table: one line per value, the chosen one marked."""
    head = ["value", "ACC mean", *(f"ACC s{s}" for s in seeds), "seeds"]
    lines = [head] + [[str(r["value"]), f"{r['acc_mean']:.4f}",
                       *(f"{r['acc_per_seed'][str(s)]:.4f}" for s in seeds), str(r["n_seeds"])] for r in rows]
    widths = [max(len(line[i]) for line in lines) for i in range(len(head))]
    text = ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in lines]
    return "\n".join(t + ("   <- chosen" if i - 1 == chosen else "") for i, t in enumerate(text))


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Choose a method's hyperparameter by pi_theta's ACC on "
                                f"validation seeds (run seeds >= {VALIDATION_SEEDS_START}).")
    p.add_argument("--config", required=True, help="the preset every run starts from, e.g. configs/default.yaml")
    p.add_argument("--method", required=True, help="the learning rule, e.g. ewc")
    p.add_argument("--param", required=True, help="the dotted config name to tune, e.g. ewc.lambda")
    p.add_argument("--values", required=True, help="comma-separated values, e.g. 1,10,100,1000")
    p.add_argument("--seeds", required=True,
                   help=f"comma-separated validation run seeds (>= {VALIDATION_SEEDS_START}), e.g. 1000,1001")
    p.add_argument("--output", required=True, type=Path, help="folder of the run folders and the tune-*.json")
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
    try:
        seeds = _ints(args.seeds, "--seeds")
        values = _values(args.values)
        runs = grid(args.config, args.method, args.param, values, seeds, args.protocol)
    except TuneError as e:
        return fail(str(e))
    output = args.output.resolve()
    jobs = [plan(spec, output) for _, specs in runs for spec in specs]
    todo = [j for j in jobs if j.action != "skip"]
    print(f"tune {args.method} {args.param} over {values} on seeds {seeds}: {len(jobs)} runs in {output}, "
          f"{len(jobs) - len(todo)} finished (skipped)", flush=True)
    failed = []
    if todo:
        workers = args.workers or os.cpu_count() or 1
        launcher = LocalLauncher(workers)
        try:
            failed = _drive(launcher, todo, workers, lambda m: print(m, flush=True))
        finally:
            launcher.close()
    if failed:
        print("failed runs (see each log.txt; run the same command again to retry them):\n"
              + "\n".join(f"  {j.spec.name}: {j.log}" for j in failed), flush=True)
        return 1
    rows = []
    for value, specs in runs:
        per_seed = {str(s.seed): _acc(output / s.name) for s in specs}
        mean = sum(per_seed.values()) / len(per_seed)
        rows.append({"value": as_number(value), "acc_mean": mean, "acc_per_seed": per_seed, "n_seeds": len(specs),
                     "runs": [s.name for s in specs]})
    best = choose([r["acc_mean"] for r in rows])
    print(table(rows, seeds, best))
    record = {"method": args.method, "param": args.param, "config": args.config, "protocol": runs[0][1][0].protocol,
              "seeds": seeds, "score": "mean over seeds of metrics_by_policy.pi_theta.acc (pi_theta's summary ACC)",
              "values": rows, "chosen": None if best is None else rows[best]["value"]}
    path = output / f"tune-{args.method}-{args.param}.json"
    output.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(json_safe(record), indent=2, allow_nan=False) + "\n")  # an undefined ACC: null
    if best is None:
        print(f"no value has a defined pi_theta ACC on every seed; nothing chosen ({path})")
        return 1
    print(f"chosen: {args.param} = {rows[best]['value']} (pi_theta ACC {rows[best]['acc_mean']:.4f}); written to {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
