"""Leaderboard: finished ``results.json`` files -> ``leaderboards/results.csv`` and ``README.md``.

Run ``python -m llftc_bench.leaderboard [--runs DIR ...] [--out leaderboards]
[--wandb disabled|offline|online]``. Result files are read through
:func:`llftc_bench.protocol.results.read_results` (schema 1 and 2). The default ``--runs`` is ``leaderboards/runs`` (the
committed result files) and nothing else, so the committed tables regenerate from the
committed files alone.

Rows (grouping, numbers): :mod:`llftc_bench.analysis.leaderboard_rows`.

Outputs: ``results.csv`` has machine-readable columns (``<metric>_mean``, ``_low``,
``_high``, full precision; empty = undefined) for plots and scripts. ``README.md`` fits a
screen: the command that generated it, the ranking figure (``plots/ranking.png`` beside it,
when present), the main table (the columns of :data:`MAIN_COLUMNS`), the suite's gates and
claims, and a provenance section computed from the result files (commit, sweep command,
runs, summed and per-run wall time, package versions). ``all-columns.md`` beside it has
every formatted column (:func:`table_rows`, ``0.60 [0.40, 0.80]``), their definitions and
the result files of every row. No date is written, so regenerating from the same files gives
the same bytes. Rows are sorted by protocol, then ACC descending (undefined last), then
method, config hash, commit.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.analysis.episode_stats import late_tasks
from llftc_bench.analysis.gates import gate_lines
from llftc_bench.analysis.identical import identical_lines
from llftc_bench.analysis.leaderboard_rows import (
    BASELINE,
    DEFAULT_RUNS,
    METRICS,
    UNPAIRED_KEYS,
    Row,
    Stat,
    aggregate,
    collect,
    collect_all,
)
from llftc_bench.analysis.run_counts import unranked_lines
from llftc_bench.analysis.triples import check_triples, outside_triples
from llftc_bench.evaluation.claims import CLAIMS
from llftc_bench.evaluation.statistics import Interval
from llftc_bench.protocol.results import RunResults
from llftc_bench.reports.leaderboard_text import LATE_HEADER, LEGEND, MAIN_LEGEND, PER_TASK_HEADER, TIES_HEADER
from llftc_bench.reports.provenance import provenance_lines
from llftc_bench.reports.suites import suite_gates, suite_label

__all__ = ["Row", "Stat", "METRICS", "BASELINE", "UNPAIRED_KEYS", "collect", "collect_all", "aggregate", "write",
           "DEFAULT_RUNS", "DEFAULT_OUT", "MAIN_COLUMNS", "main_table", "provenance_lines", "table_rows",
           "check_triples", "outside_triples"]

DEFAULT_OUT = Path("leaderboards")
#: the ranking figure, relative to a leaderboard's folder (``python -m llftc_bench.plot``'s ``leaderboard.png``)
RANKING = Path("plots/ranking.png")
#: pi_theta ACC against the memory budget (``budget.png`` of ``python -m llftc_bench.plot``), where there is one
BUDGET_FIGURE = Path("plots/budget.png")


# --------------------------------------------------------------------------- write

#: pi_theta alone from the per-episode records: (key, README header)
THETA_COLUMNS = (("acc", "pi_theta ACC"), ("bwt", "pi_theta BWT"), ("plasticity", "pi_theta plasticity"),
                 ("forgetting", "pi_theta forgetting"), ("fwt", "pi_theta FWT"))
#: the paired columns: (key, README header)
PAIRED_COLUMNS = (("acc_vs_finetune", "ACC - finetune"), ("bwt_vs_finetune", "BWT - finetune"),
                  ("llftc_vs_pi", "LLfTC - pi (success)"))

def _file_key(key: str) -> str:
    """A file metric's CSV name: ``theta_acc`` -> ``theta_acc_file``, apart from the two-level
    ``theta_acc_*`` columns of the same name (before, both were ``theta_acc_mean``, and a
    reader of the CSV got the file metric where it asked for the two-level one)."""
    return f"{key}_file" if key.startswith("theta_") else key


CSV_COLUMNS = ["method", "protocol", "config_hash", "git_commit", "seeds", "task_orders", "episodes_per_cell"] + [
    f"theta_{key}_{part}" for key, _ in THETA_COLUMNS for part in ("mean", "low", "high")
] + [f"{key}_{part}" for key, _ in PAIRED_COLUMNS for part in ("mean", "low", "high")] + [
    "iqm_acc", "p_improvement_vs_finetune", "acc_ties"] + [
    f"{_file_key(key)}_{part}" for key, _, _ in METRICS for part in ("mean", "low", "high")
] + ["memory_capacity", "memory_per_task", "memory_selection", "kept_offered"] + [
    f"{c.key}_{part}" for c in CLAIMS for part in ("mean", "low", "high")] + ["identical_to"] + [
    "runs_launched", "runs_diverged", "runs_missing", "late_tasks", "late_task_names", "per_task"]


#: The README's main table: headers of :func:`table_rows`, in this order (at most 14, so it
#: fits a screen). Every column, these included, is in ``all-columns.md`` and ``results.csv``.
#: Add a column to :func:`table_rows` first, then name it here.
#: the buffer's budget and selection rule (``300 b``, ``2000/task b``) and kept / offered per task position
MEMORY_HEADER, KEPT_HEADER = "memory", "kept/offered per task"
#: (where the rows' buffers differ, :func:`main_table` adds those two after method and runs)
MAIN_COLUMNS: tuple[str, ...] = (
    "method", "protocol", "runs", "pi_theta ACC", "pi_theta BWT", "pi_theta plasticity", "pi_theta forgetting",
    "ACC - finetune", TIES_HEADER, "LLfTC - pi (success)", "mean actions", "wall time (s)",
)


def _paired(r: Row) -> dict[str, Interval | None]:
    return {"acc_vs_finetune": r.vs_finetune.get("acc"), "bwt_vs_finetune": r.vs_finetune.get("bwt"),
            "llftc_vs_pi": r.combined}


def _iv(iv: Interval | None, paired: bool = False) -> str:
    if iv is None:
        return "n/a"
    s = f"{iv.value:.2f} [{iv.low:.2f}, {iv.high:.2f}]"
    if paired and not iv.distinguishable:
        s += " ≈"
    return s


def _iv_csv(iv: Interval | None) -> list[str]:
    return ["", "", ""] if iv is None else [_csv_num(iv.value), _csv_num(iv.low), _csv_num(iv.high)]


def _short(commit: str) -> str:
    return commit[:10] if len(commit) == 40 else commit


def _csv_num(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else ""


def table_rows(rows: Sequence[Row]) -> tuple[list[str], list[list[str]]]:
    """The README table: header and formatted cells (also what goes to wandb)."""
    header = ["method", "protocol", "config hash", "commit", "runs", "task orders (n distinct)",
              "test episodes per cell"] + [h for _, h in THETA_COLUMNS] + [h for _, h in PAIRED_COLUMNS] + [
        "IQM pi_theta ACC", "P(better than finetune)", TIES_HEADER] + [h for _, h, _ in METRICS] + [
        MEMORY_HEADER, KEPT_HEADER, LATE_HEADER, PER_TASK_HEADER]
    cells = []
    for r in rows:
        fmt = lambda v: "n/a" if not math.isfinite(v) else f"{v:.2f}"  # noqa: E731
        cells.append(
            [r.method, r.protocol, r.config_hash, _short(r.git_commit), r.run_counts.label(), str(r.task_orders),
             str(r.episodes) if r.episodes else "n/a"]
            + [_iv(r.theta.get(k)) for k, _ in THETA_COLUMNS]
            + [_iv(_paired(r)[k], paired=True) for k, _ in PAIRED_COLUMNS]
            + [fmt(r.agg.iqm_acc), fmt(r.agg.p_improvement), ", ".join(r.ties) or "-"]
            + [r.stats[k].format(d) for k, _, d in METRICS]
            + [r.memory.label, " ".join(fmt(v) for v in r.kept_offered_mean) or "n/a", _late_cell(r),
               "; ".join(f"{t} {fmt(a)} -> {fmt(b)}" for t, (a, b) in r.tasks.items()) or "n/a"]
        )
    return header, cells


def _late_cell(r: Row) -> str:
    if not r.tasks:
        return "n/a"
    late = late_tasks(r.tasks)
    return f"{len(late)} ({', '.join(late)})" if late else "0"


def _columns(rows: Sequence[Row]) -> tuple[str, ...]:
    """:data:`MAIN_COLUMNS`, with the memory and its kept/offered where the rows' buffers differ (a
    budget axis), the LLfTC column left out then when no row has it (at most 14 in all)."""
    if len({r.memory for r in rows}) < 2:
        return MAIN_COLUMNS
    cols = [c for c in MAIN_COLUMNS if c != "LLfTC - pi (success)" or any(r.combined is not None for r in rows)]
    cols.insert(cols.index("method") + 1, MEMORY_HEADER)
    cols.insert(cols.index("runs") + 1, KEPT_HEADER)
    return tuple(cols)


def main_table(rows: Sequence[Row]) -> tuple[list[str], list[list[str]]]:
    """The README's main table: the :data:`MAIN_COLUMNS` of :func:`table_rows`. Where two rows
    share a method and protocol (other configs or commits), their method cell names the
    config hash and commit that tell them apart."""
    header, cells = table_rows(rows)
    columns = _columns(rows)
    missing = [c for c in columns if c not in header]
    if missing:
        raise ValueError(f"MAIN_COLUMNS names {missing}, which table_rows does not have")
    idx = [header.index(c) for c in columns]
    shown = MEMORY_HEADER in columns

    def key(r: Row) -> tuple:
        return (r.method, r.protocol, r.memory if shown else None)

    count: dict[tuple, int] = {}
    for r in rows:
        count[key(r)] = count.get(key(r), 0) + 1
    out = []
    for r, c in zip(rows, cells, strict=True):
        c = list(c)
        if count[key(r)] > 1:
            c[header.index("method")] = f"{r.method} ({r.config_hash}, {_short(r.git_commit)})"
        out.append([c[i] for i in idx])
    return list(columns), out


def _md_table(header: Sequence[str], cells: Sequence[Sequence[str]]) -> list[str]:
    return (["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
            + ["| " + " | ".join(c) + " |" for c in cells])


def write(rows: Sequence[Row], out_dir: Path | str, command: str | None = None, suite: str | None = None,
          results: Sequence[RunResults] | None = None, every: Sequence[RunResults] | None = None
          ) -> tuple[Path, Path]:
    """Write ``out_dir/results.csv``, ``out_dir/README.md`` and ``out_dir/all-columns.md``;
    returns the first two paths. ``command`` is the command line printed in both Markdown files
    (default: the default command); ``suite`` adds that suite's learnability gates
    (:mod:`llftc_bench.analysis.gates`); ``results`` (the rows' result files) adds the provenance
    section; ``every`` (the result files of any status) adds the groups without a finished run."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "results.csv"
    lines_csv = []
    for r in rows:
        lines_csv.append(
            [r.method, r.protocol, r.config_hash, r.git_commit, len(r.seeds), r.task_orders, r.episodes]
            + [v for k, _ in THETA_COLUMNS for v in _iv_csv(r.theta.get(k))]
            + [v for k, _ in PAIRED_COLUMNS for v in _iv_csv(_paired(r)[k])]
            + [_csv_num(r.agg.iqm_acc), _csv_num(r.agg.p_improvement), " ".join(r.ties)]
            + [_csv_num(getattr(r.stats[k], part)) for k, _, _ in METRICS for part in ("mean", "low", "high")]
            + ["unbounded" if r.memory.capacity is None else r.memory.capacity, r.memory.per_task, r.memory.selection,
               " ".join(_csv_num(v) or "nan" for v in r.kept_offered_mean)]
            + [v for c in CLAIMS for v in _iv_csv(r.claims.get(c.key))] + [" ".join(r.identical_to)]
            + [r.run_counts.launched, r.run_counts.diverged, r.run_counts.missing,
               len(late_tasks(r.tasks)) if r.tasks else "", " ".join(late_tasks(r.tasks)),
               "; ".join(f"{t} {_csv_num(a)} {_csv_num(b)}" for t, (a, b) in r.tasks.items())]
        )
    for cells in lines_csv:
        check_triples(CSV_COLUMNS, [str(c) for c in cells])
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        w.writerows(lines_csv)
    command = command or "python -m llftc_bench.leaderboard"
    title = "# llftc_bench leaderboard" + (f": suite `{suite_label(suite)}`" if suite else "")
    head = [title, "", "Generated by the command below from the finished result files; do not edit by hand.", "",
            "```", command, "```", ""]
    lines = list(head)
    if (out_dir / RANKING).is_file():
        lines += [f"![pi_theta ACC per row with its 90% interval]({RANKING.as_posix()})", "",
                  f"`{RANKING.as_posix()}`: pi_theta ACC per row with its interval (`leaderboard.png` of "
                  "`python -m llftc_bench.plot <run> --leaderboard results.csv`).", ""]
    if (out_dir / BUDGET_FIGURE).is_file():
        lines += [f"![pi_theta ACC against the memory budget]({BUDGET_FIGURE.as_posix()})", "",
                  f"`{BUDGET_FIGURE.as_posix()}`: pi_theta ACC against the shared buffer's capacity per method and "
                  "selection rule, the per-task (unbounded) rows as reference lines (`budget.png` of the same "
                  "command).", ""]
    lines += ["## Main table", "", MAIN_LEGEND, ""] + _md_table(*main_table(rows))
    lines += [""] + identical_lines(rows)
    if suite is not None:
        lines += [""] + gate_lines(rows, suite_gates(suite))
    incomplete = [r for r in rows if not r.run_counts.complete]
    lost = unranked_lines(every) if every is not None else []
    if incomplete or lost:
        lines += ["", "## Runs lost", "", "Rows averaged over their finished runs only, listed after the complete rows "
                  "and not ranked (a diverged or missing run is where a method failed or cost most; "
                  "`llftc_bench/analysis/run_counts.py`):", ""]
        lines += [f"- {r.method} / {r.protocol} / {r.config_hash}: {r.run_counts.label()}" for r in incomplete] + lost
    warnings = [w for r in rows for w in r.warnings]
    if warnings:
        lines += ["", "## Warnings", ""] + [f"- {w}" for w in warnings]
    if results is not None:
        lines += [""] + provenance_lines(results, suite)
    readme = out_dir / "README.md"
    readme.write_text("\n".join(lines) + "\n")

    title_all = "# llftc_bench leaderboard: every column" + (f", suite `{suite_label(suite)}`" if suite else "")
    every = [title_all, "", "Generated by the command below beside [README.md](README.md), from the same rows; "
             "do not edit by hand.", "", "```", command, "```", "", LEGEND, ""] + _md_table(*table_rows(rows))
    every += ["", "## Result files", ""]
    for r in rows:
        every.append(
            f"- {r.method} / {r.protocol} / {r.config_hash} / {_short(r.git_commit)}: "
            + ", ".join(f"`{p}`" for p in r.runs)
        )
    (out_dir / "all-columns.md").write_text("\n".join(every) + "\n")
    return csv_path, readme
