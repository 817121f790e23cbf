"""The methods x suites table the README leads with, from the suites' leaderboards (their ``results.csv``);
the command that writes it is :mod:`llftc_bench.cli.summary`.
"""
from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.reports.suites import leaderboard_suites

BEGIN = "<!-- suites table: python -m llftc_bench.cli.summary --write README.md -->"
END = "<!-- end of suites table -->"
#: the methods' order in the table: learning methods, then the references and baselines
ORDER = ("gem", "agem", "er", "ewc", "ewc_online", "finetune", "joint", "single", "pi_only", "random")


def _ordered(methods: set[str]) -> list[str]:
    """``methods`` in :data:`ORDER`, then any other (a method added since) by name."""
    return [m for m in ORDER if m in methods] + sorted(methods - set(ORDER))


def _num(s: str) -> float:
    return float(s) if s not in ("", None) else math.nan


def _cell(row: dict[str, str], key: str) -> str:
    m, lo, hi = (_num(row.get(f"theta_{key}_{p}", "")) for p in ("mean", "low", "high"))
    return "n/a" if math.isnan(m) else f"{m:.2f} [{lo:.2f}, {hi:.2f}]"


def _lost(row: dict[str, str]) -> str:
    """`` (8 of 10 runs)`` for a row with runs diverged, unfinished or missing (its leaderboard does not rank
    it: llftc_bench/analysis/run_counts.py); "" for a complete row or a CSV without the counts."""
    if not row.get("runs_launched"):
        return ""
    planned = int(row["runs_launched"]) + int(row.get("runs_missing") or 0)
    return f" ({row['seeds']} of {planned} runs)" if int(row["seeds"]) < planned else ""


def _memory(row: dict[str, str]) -> str:
    """A row's buffer as the leaderboard names it (``300 b``, ``2000/task b``, ``unbounded``); "" for a CSV without it."""
    if not row.get("memory_capacity"):
        return ""
    if row["memory_capacity"] == "unbounded":
        return "unbounded"
    return f"{row['memory_capacity']}{'/task' if row.get('memory_per_task') == 'True' else ''} {row['memory_selection']}"


def _suite_memory(suite: str) -> str:
    """The suite preset's buffer, named as :func:`_memory` names a row's."""
    from llftc_bench.config.presets import load_preset, suite_preset

    b = load_preset(suite_preset(suite)).buffer
    return f"{b.capacity}{'/task' if b.per_task else ''} {b.selection}"


def read_rows(root: Path) -> dict[str, list[dict[str, str]]]:
    """suite -> every row of its ``results.csv`` (suites without one left out)."""
    out = {}
    for suite in leaderboard_suites():
        f = root / suite / "results.csv"
        if f.is_file():
            with f.open() as fh:
                out[suite] = list(csv.DictReader(fh))
    return out


def read_suites(root: Path) -> dict[str, dict[str, dict[str, str]]]:
    """suite -> method -> its leaderboard row: the one with the suite preset's buffer when the
    leaderboard has rows of several buffers (a budget axis), then the one with the most seeds."""
    out: dict[str, dict[str, dict[str, str]]] = {}
    for suite, rows in read_rows(root).items():
        own = _suite_memory(suite) if len({_memory(r) for r in rows}) > 1 else None
        best: dict[str, dict[str, str]] = {}
        for row in rows:
            m = row["method"]
            rank = (own is None or _memory(row) == own, int(row["seeds"]))
            if m not in best or rank > (own is None or _memory(best[m]) == own, int(best[m]["seeds"])):
                best[m] = row
        out[suite] = best
    return out


def memory_table(suite: str, rows: list[dict[str, str]]) -> list[str]:
    """Methods x buffers of one suite's leaderboard (pi_theta ACC per cell); [] with one buffer only."""
    memories = sorted({_memory(r) for r in rows}, key=lambda k: (k.split()[0].endswith("/task"),
                                                                int(k.split()[0].split("/")[0]), k))
    if len(memories) < 2:
        return []
    cell = {(r["method"], _memory(r)): r for r in rows}
    methods = _ordered({m for m, _ in cell})
    lines = ["", f"`{suite}`, methods x memory (capacity, `/task`: of each task, and selection rule), pi_theta ACC "
             f"[90% two-level interval], runs per cell in parentheses:", "",
             "| method | " + " | ".join(memories) + " |", "|---|" + "---|" * len(memories)]
    for m in methods:
        lines.append(f"| {m} | " + " | ".join(
            "-" if (m, k) not in cell else f"{_cell(cell[(m, k)], 'acc')} ({cell[(m, k)]['seeds']})"
            for k in memories) + " |")
    return lines


def table(root: Path) -> list[str]:
    """The Markdown lines of the table (between the markers)."""
    suites = read_suites(root)
    if not suites:
        return ["No suite leaderboard yet (`<leaderboards>/<suite>/results.csv`): run "
                "`python -m llftc_bench.compare baselines/<suite>.yaml`."]
    names = [s for s in leaderboard_suites() if s in suites]
    methods = _ordered({m for s in names for m in suites[s]})
    lines = ["| method | " + " | ".join(f"{s}: ACC / BWT" for s in names) + " |",
             "|---|" + "---|" * len(names)]
    for m in methods:
        cells = []
        for s in names:
            r = suites[s].get(m)
            cells.append("-" if r is None else f"{_cell(r, 'acc')} / {_cell(r, 'bwt')}{_lost(r)}")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    sizes = []
    for s in names:
        rows = list(suites[s].values())
        episodes = max(int(r["episodes_per_cell"] or 0) for r in rows)  # pi_only, random: 0 (no pi_theta test)
        runs = sorted({int(r["seeds"]) for r in rows})  # a suite part-way through its sweep: "1-5"
        count = str(runs[0]) if len(runs) == 1 else f"{runs[0]}-{runs[-1]}"
        sizes.append(f"{s}: {rows[0]['protocol']}, {count} runs per method "
                     f"(seeds x task orders), {episodes} test episodes per cell")
    lines += ["", "pi_theta alone, mean over the finished runs [90% two-level interval]; `(k of n runs)`: runs "
              "diverged or missing, the row is not ranked on its leaderboard; `-`: not run; " + "; ".join(sizes) + "."]
    missing = [s for s in leaderboard_suites() if s not in suites]
    if missing:
        lines.append(f"Not measured yet: {', '.join(missing)}.")
    own = {s: _suite_memory(s) for s in names if len({_memory(r) for r in read_rows(root)[s]}) > 1}
    if own:
        lines.append("Suites with several buffers show the rows with their preset's: "
                     + ", ".join(f"{s} {k}" for s, k in own.items()) + ".")
    for s in own:
        lines += memory_table(s, read_rows(root)[s])
    return lines


def replace_block(text: str, lines: Sequence[str], begin: str = BEGIN, end: str = END) -> str:
    """``text`` with the block between ``begin`` and ``end`` (default: the suites table's markers)
    replaced by ``lines``."""
    if begin not in text or end not in text:
        raise ValueError(f"the file has no block between {begin!r} and {end!r}; add both marker lines where the "
                         "table goes")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return head + begin + "\n" + "\n".join(lines) + "\n" + end + tail
