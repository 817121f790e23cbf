"""The tuning grid of ``python -m llftc_bench.tune`` (:mod:`llftc_bench.cli.tune`'s module doc has the
command): the runs of each value on the validation seeds (:func:`grid`), their scores
(:func:`scored_rows`), the rule that chooses a value (:func:`choose`, :func:`eligible`) and the printed
table (:func:`table`). The runs are driven by :func:`llftc_bench.experiments.drive.drive`, as a sweep's are.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from llftc_bench.experiments.sweep import MANAGED, Order, RunSpec, Sweep, SweepError, expand
from llftc_bench.protocol.results import read_results
from llftc_bench.protocol.seeds import seed_split_problems

__all__ = ["TuneError", "as_number", "choose", "eligible", "grid", "lowest", "scored_rows", "scores", "shown",
           "table", "task_means"]


class TuneError(ValueError):
    """Bad arguments of the tuning command; the message names the value, the rule and the fix."""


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


def scores(run_dir: Path) -> tuple[float, list[float]]:
    """pi_theta's summary ACC of a finished run (NaN when undefined) and its final accuracy per task
    (the last test row: after all training; NaN where a task was not tested)."""
    res = read_results(run_dir)
    v = (res.metrics_by_policy.get("pi_theta") or {}).get("acc")
    final = res.policies["pi_theta"].final[0] if "pi_theta" in res.policies else []
    return math.nan if v is None else float(v), [math.nan if x is None else float(x) for x in final]


def scored_rows(runs: Sequence[tuple[tuple[str, ...], list[RunSpec]]], params: Sequence[str],
                output: Path) -> list[dict[str, Any]]:
    """One row per value of :func:`grid`'s ``runs``, from the finished runs under ``output``: the value
    (a number or string; a mapping name -> value for several ``params``), pi_theta's ACC mean and per seed,
    each task's final accuracy (the mean over the seeds), the number of seeds and the run names."""
    rows = []
    for combo, specs in runs:
        by_seed = {str(s.seed): scores(output / s.name) for s in specs}
        per_seed = {k: acc for k, (acc, _) in by_seed.items()}
        mean = sum(per_seed.values()) / len(per_seed)
        value = (as_number(combo[0]) if len(params) == 1
                 else {p: as_number(v) for p, v in zip(params, combo, strict=True)})
        rows.append({"value": value, "acc_mean": mean, "acc_per_seed": per_seed,
                     "task_acc": task_means([t for _, t in by_seed.values()]), "n_seeds": len(specs),
                     "runs": [s.name for s in specs]})
    return rows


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
    lines = [head] + [[shown(r["value"]), f"{r['acc_mean']:.4f}",
                       *(f"{r['acc_per_seed'][str(s)]:.4f}" for s in seeds), f"{lowest(r['task_acc']):.4f}",
                       str(r["n_seeds"])] for r in rows]
    widths = [max(len(line[i]) for line in lines) for i in range(len(head))]
    text = ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in lines]
    return "\n".join(t + ("   <- chosen" if i - 1 == chosen else "") for i, t in enumerate(text))


def shown(value: Any) -> str:
    """A value as the table prints it: a mapping of several names as its values joined by commas."""
    return ",".join(str(v) for v in value.values()) if isinstance(value, dict) else str(value)
