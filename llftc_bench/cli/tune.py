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
import itertools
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


def grid(config: str, method: str, params: Sequence[str], values: Sequence[Sequence[str]], seeds: list[int],
         protocol: str | None) -> list[tuple[tuple[str, ...], list[RunSpec]]]:
    """Per combination of values (one of each of ``values[i]`` for ``params[i]``, the first varying
    slowest), the runs of that combination (one per seed), validated like a sweep's; :class:`TuneError`
    on bad input."""
    from llftc_bench.config import ConfigError, method_sections, parse_cli
    from llftc_bench.methods import METHODS, MethodLoadError, is_spec, load_method
    from llftc_bench.protocol.plan import method_names

    problems = seed_split_problems(seeds)
    if problems:
        raise TuneError(f"--seeds: {problems[0]}" + (f" (and {len(problems) - 1} more test seed(s))"
                                                      if len(problems) > 1 else ""))
    if is_spec(method):
        try:
            load_method(method)
        except MethodLoadError as e:
            raise TuneError(str(e)) from None
    if method not in METHODS:
        raise TuneError(f"--method {method!r}: expected a learning rule with hyperparameters to tune, one of "
                        f"{list(METHODS)}" + (" (a baseline learns nothing)" if method in method_names() else ""))
    if len(params) != len(values):
        raise TuneError(f"{len(params)} --param and {len(values)} --values: expected one --values after each --param")
    if len(set(params)) != len(params):
        raise TuneError(f"--param {list(params)}: expected each name once (list all its values in one --values)")
    own = load_method(method).config_section
    sections = [name for name, _ in method_sections(method)]
    for param in params:
        name = param.replace("-", "_")
        if name in MANAGED or "." not in param:
            raise TuneError(f"--param {param!r}: expected a dotted config name such as ewc.lambda or policy.lr (not "
                            f"one of the names a sweep sets itself: {list(MANAGED)})")
        section = param.split(".", 1)[0].replace("-", "_")
        if section in sections and section != own:
            raise TuneError(f"--param {param!r} belongs to method section {section!r}, which method {method!r} does "
                            f"not read (its section: {own!r}); a value would change nothing. Fix: tune a parameter "
                            f"of {own or 'the policy section'}" + (f", e.g. --param {own}.<field>" if own else ""))
    try:
        base = parse_cli(["--config", config, "--method", method] + (["--protocol", protocol] if protocol else []))
    except ConfigError as e:
        raise TuneError(f"--config {config}: " + "; ".join(e.problems)) from None
    order = Order("preset", tuple(base.scenes), tuple(base.tasks))
    out: list[tuple[tuple[str, ...], list[RunSpec]]] = []
    names: dict[str, str] = {}
    for combo in itertools.product(*values):
        shown = ", ".join(f"{p} = {v!r}" for p, v in zip(params, combo, strict=True))
        sweep = Sweep(path=Path(config), preset=Path(config), methods=(method,), seeds=tuple(seeds),
                      protocols=(base.protocol,), orders=(order,),
                      flags={**dict(zip(params, combo, strict=True)), "wandb": "disabled"})
        try:
            runs = expand(sweep)
        except SweepError as e:
            raise TuneError(f"--param {shown}: " + "; ".join(e.problems)) from None
        if runs[0].name in names:
            raise TuneError(f"--values: {shown} and {names[runs[0].name]} give the same config (run "
                            f"{runs[0].name}); list each value once")
        names[runs[0].name] = shown
        out.append((combo, runs))
    return out


def _scores(run_dir: Path) -> tuple[float, list[float]]:
    """pi_theta's summary ACC of a finished run (NaN when undefined) and its final accuracy per task
    (the last test row: after all training; NaN where a task was not tested)."""
    res = read_results(run_dir)
    v = (res.metrics_by_policy.get("pi_theta") or {}).get("acc")
    final = res.policies["pi_theta"].final[0] if "pi_theta" in res.policies else []
    return math.nan if v is None else float(v), [math.nan if x is None else float(x) for x in final]


def task_means(per_seed: Sequence[Sequence[float]]) -> list[float]:
    """Per task, the mean over seeds of the final accuracy (NaN when a seed lacks it)."""
    return [sum(col) / len(col) for col in zip(*per_seed, strict=True)] if per_seed else []


def lowest(task_acc: Sequence[float]) -> float:
    """The lowest task accuracy; NaN when there is none or one is undefined."""
    return min(task_acc) if task_acc and all(math.isfinite(a) for a in task_acc) else math.nan


def eligible(task_acc: Sequence[float], floor: float | None) -> bool:
    """Whether a value may be chosen under ``--task-floor``: every task's mean final accuracy is at least the floor."""
    return floor is None or lowest(task_acc) >= floor - 1e-9


def table(rows: list[dict[str, Any]], seeds: list[int], chosen: int | None) -> str:
    """The printed table: one line per value, the chosen one marked."""
    head = ["value", "ACC mean", *(f"ACC s{s}" for s in seeds), "lowest task", "seeds"]
    lines = [head] + [[_shown(r["value"]), f"{r['acc_mean']:.4f}",
                       *(f"{r['acc_per_seed'][str(s)]:.4f}" for s in seeds), f"{lowest(r['task_acc']):.4f}",
                       str(r["n_seeds"])] for r in rows]
    widths = [max(len(line[i]) for line in lines) for i in range(len(head))]
    text = ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in lines]
    return "\n".join(t + ("   <- chosen" if i - 1 == chosen else "") for i, t in enumerate(text))


def _shown(value: Any) -> str:
    """A value as the table prints it: a mapping of several names as its values joined by commas."""
    return ",".join(str(v) for v in value.values()) if isinstance(value, dict) else str(value)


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
            failed = _drive(launcher, todo, workers, lambda m: print(m, flush=True))
        finally:
            launcher.close()
    if failed:
        print("failed runs (see each log.txt; run the same command again to retry them):\n"
              + "\n".join(f"  {j.spec.name}: {j.log}" for j in failed), flush=True)
        return 1
    rows = []
    for combo, specs in runs:
        scores = {str(s.seed): _scores(output / s.name) for s in specs}
        per_seed = {k: acc for k, (acc, _) in scores.items()}
        mean = sum(per_seed.values()) / len(per_seed)
        value = (as_number(combo[0]) if len(params) == 1
                 else {p: as_number(v) for p, v in zip(params, combo, strict=True)})
        rows.append({"value": value, "acc_mean": mean, "acc_per_seed": per_seed,
                     "task_acc": task_means([t for _, t in scores.values()]), "n_seeds": len(specs),
                     "runs": [s.name for s in specs]})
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
    print(f"chosen: {param} = {_shown(rows[best]['value'])} (pi_theta ACC {rows[best]['acc_mean']:.4f}); "
          f"written to {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
