"""A leaderboard's provenance section, computed from its result files alone: the sweep that
measures the rows, and per recorded commit each method's runs with their wall times."""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import yaml

from llftc_bench.protocol.results import RunResults

#: where the sweep files are looked up for the provenance section's command (relative to the working directory)
SWEEPS = Path("baselines")


def _sweep_command(results: Sequence[RunResults], suite: str | None, sweeps: Path = SWEEPS) -> str | None:
    """``python -m llftc_bench.compare <file>`` for the first sweep file under ``sweeps``
    (sorted by name) that measures ``suite`` (its ``suite:`` key; none for the default preset)
    and whose methods, seeds and protocols hold every one of ``results``; None when none does."""
    methods = {r.meta.method for r in results}
    seeds = {r.meta.seed for r in results}
    protocols = {r.meta.protocol for r in results}
    for f in sorted(sweeps.glob("*.yaml")) if sweeps.is_dir() else []:
        try:
            raw = yaml.safe_load(f.read_text())
        except (OSError, UnicodeDecodeError, yaml.YAMLError):
            continue
        if not isinstance(raw, dict) or raw.get("suite") != suite:
            continue
        try:
            if methods <= set(raw.get("methods") or ()) and seeds <= set(raw.get("seeds") or ()) \
                    and protocols <= set(raw.get("protocols") or ()):
                return f"python -m llftc_bench.compare {f.as_posix()}"
        except TypeError:  # unhashable entries: not a sweep this leaderboard can name
            continue
    return None


def _seconds(s: float) -> str:
    return f"{s:.1f} s ({s / 3600:.2f} h)" if s >= 3600 else f"{s:.1f} s ({s / 60:.1f} min)"


def provenance_lines(results: Sequence[RunResults], suite: str | None = None, sweeps: Path = SWEEPS) -> list[str]:
    """The README's provenance section, from the result files alone: the sweep command (see
    :func:`_sweep_command`), then per recorded commit the runs of each method with their
    summed and per-run ``wall_time_s`` (mean, min-max), and the package versions recorded."""
    lines = ["## Provenance", "",
             "Computed from the result files (`git_commit`, `wall_time_s`, `versions` of each `results.json`). "
             "Wall time is each run's own, summed over runs; runs that ran side by side overlap in time."]
    command = _sweep_command(results, suite, sweeps)
    if command is not None:
        lines += ["", f"Sweep: `{command}` (`--dry-run` prints each run's `python -m llftc_bench.run` command)."]
    by_commit: dict[str, list[RunResults]] = {}
    for r in results:
        by_commit.setdefault(r.meta.git_commit or "unknown", []).append(r)
    for commit in sorted(by_commit):
        members = by_commit[commit]
        walls = [float(r.wall_time_s) for r in members if r.wall_time_s is not None]
        lines += ["", f"Commit `{commit}`: {len(members)} runs, wall time {_seconds(sum(walls))} summed.", "",
                  "| method | runs | seeds | task orders | wall time summed (s) | per run: mean (s) | per run: min-max (s) |",
                  "|---|---|---|---|---|---|---|"]
        methods: dict[str, list[RunResults]] = {}
        for r in members:
            methods.setdefault(r.meta.method, []).append(r)
        for m in sorted(methods):
            rs = methods[m]
            w = [float(r.wall_time_s) for r in rs if r.wall_time_s is not None]
            seeds = sorted({r.meta.seed for r in rs})
            orders = len({tuple(r.meta.slots()) for r in rs})
            timing = (f"{sum(w):.1f} | {sum(w) / len(w):.1f} | {min(w):.1f}-{max(w):.1f}" if w else "n/a | n/a | n/a")
            lines.append(f"| {m} | {len(rs)} | {', '.join(map(str, seeds))} | {orders} | {timing} |")
    versions = sorted({tuple(sorted((str(k), str(v)) for k, v in (r.meta.versions or {}).items())) for r in results})
    if len(versions) == 1:
        lines += ["", "Package versions: " + ", ".join(f"{k} {v}" for k, v in versions[0]) + "."]
    elif versions:
        lines += ["", f"Package versions: {len(versions)} different sets among the runs (see each `results.json`)."]
    return lines


__all__ = ["SWEEPS", "provenance_lines"]
