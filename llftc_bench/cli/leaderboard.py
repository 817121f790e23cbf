"""Leaderboard: finished ``results.json`` files -> ``leaderboards/results.csv`` and ``README.md``.

Run ``python -m llftc_bench.leaderboard [--runs DIR ...] [--out leaderboards]
[--wandb disabled|offline|online]``. Result files are read through
:func:`llftc_bench.protocol.results.read_results` (schema 1 and 2). The default ``--runs`` is ``leaderboards/runs`` (the
committed result files) and nothing else, so the committed tables regenerate from the
committed files alone.

Rows (grouping, numbers): :mod:`llftc_bench.cli.leaderboard_rows`.

Outputs: ``results.csv`` has machine-readable columns (``<metric>_mean``, ``_low``,
``_high``, full precision; empty = undefined) for plots and scripts; ``README.md`` has
the formatted table (``0.60 [0.40, 0.80]``), the command that generated it and no date,
so regenerating from the same files gives the same bytes. Rows are sorted by protocol,
then ACC descending (undefined last), then method, config hash, commit.
"""

from __future__ import annotations

import argparse
import csv
import math
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.cli.gates import SUITES, gate_lines
from llftc_bench.cli.identical import identical_lines
from llftc_bench.cli.leaderboard_rows import (
    BASELINE,
    DEFAULT_RUNS,
    METRICS,
    UNPAIRED_KEYS,
    Row,
    Stat,
    aggregate,
    collect,
)
from llftc_bench.config.validate import not_a_folder
from llftc_bench.evaluation.claims import CLAIMS
from llftc_bench.evaluation.statistics import Interval

__all__ = ["Row", "Stat", "METRICS", "BASELINE", "UNPAIRED_KEYS", "collect", "aggregate", "write", "main",
           "DEFAULT_RUNS", "DEFAULT_OUT"]

DEFAULT_OUT = Path("leaderboards")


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
] + [f"{c.key}_{part}" for c in CLAIMS for part in ("mean", "low", "high")] + ["identical_to"]


#: the README column of :attr:`Row.ties`
TIES_HEADER = "ACC not told apart from (paired)"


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
    header = ["method", "protocol", "config hash", "commit", "seeds (n)", "task orders (n distinct)",
              "test episodes per cell"] + [h for _, h in THETA_COLUMNS] + [h for _, h in PAIRED_COLUMNS] + [
        "IQM pi_theta ACC", "P(better than finetune)", TIES_HEADER] + [h for _, h, _ in METRICS]
    cells = []
    for r in rows:
        fmt = lambda v: "n/a" if not math.isfinite(v) else f"{v:.2f}"  # noqa: E731
        cells.append(
            [r.method, r.protocol, r.config_hash, _short(r.git_commit), str(len(r.seeds)), str(r.task_orders),
             str(r.episodes) if r.episodes else "n/a"]
            + [_iv(r.theta.get(k)) for k, _ in THETA_COLUMNS]
            + [_iv(_paired(r)[k], paired=True) for k, _ in PAIRED_COLUMNS]
            + [fmt(r.agg.iqm_acc), fmt(r.agg.p_improvement), ", ".join(r.ties) or "-"]
            + [r.stats[k].format(d) for k, _, d in METRICS]
        )
    return header, cells


def write(rows: Sequence[Row], out_dir: Path | str, command: str | None = None, suite: str | None = None
          ) -> tuple[Path, Path]:
    """Write ``out_dir/results.csv`` and ``out_dir/README.md``; returns both paths.
    ``command`` is the command line printed in the README (default: the default command);
    ``suite`` adds that suite's learnability gates and, for ``paper``, its claims
    (:mod:`llftc_bench.cli.gates`). Rows identical to another row are listed after the table
    (:mod:`llftc_bench.cli.identical`)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "results.csv"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow(
                [r.method, r.protocol, r.config_hash, r.git_commit, len(r.seeds), r.task_orders, r.episodes]
                + [v for k, _ in THETA_COLUMNS for v in _iv_csv(r.theta.get(k))]
                + [v for k, _ in PAIRED_COLUMNS for v in _iv_csv(_paired(r)[k])]
                + [_csv_num(r.agg.iqm_acc), _csv_num(r.agg.p_improvement), " ".join(r.ties)]
                + [_csv_num(getattr(r.stats[k], part)) for k, _, _ in METRICS for part in ("mean", "low", "high")]
                + [v for c in CLAIMS for v in _iv_csv(r.claims.get(c.key))] + [" ".join(r.identical_to)]
            )
    command = command or "python -m llftc_bench.leaderboard"
    header, cells = table_rows(rows)
    lines = [
        "# llftc_bench leaderboard",
        "",
        "Generated by the command below from the finished result files listed at the end; do not edit by hand.",
        "",
        "```",
        command,
        "```",
        "",
        "One row per (method, protocol, config hash, git commit): runs of different configs or code are never "
        "averaged together. Main columns: pi_theta alone (the learned policy), ACC, BWT, plasticity (mean "
        "R[j, j]), forgetting and FWT of its summary matrix (the last pass of the cyclic protocol when every "
        "row of it was tested, else rows 0..T), each the mean over seeds [90% two-level bootstrap interval: "
        "seeds resampled, then test episodes within seeds, 2000 resamples], on `seeds (n)` seeds with `test "
        "episodes per cell` episodes each (result files of schema 1 have 1). `ACC - finetune`, `BWT - "
        "finetune`: the paired difference to finetune of the same protocol, commit and config (same seeds "
        "and test episodes), with its interval; `≈`: the interval holds 0, the two cannot be told apart. "
        "`LLfTC - pi`: the LLfTC combined test (Eq. 4) minus pi alone, success of the last row, paired on "
        "the same test seeds. IQM: rliable's interquartile mean of the per-seed pi_theta ACC; P(better "
        "than finetune): rliable's probability of improvement on the per-seed, per-task final success. "
        f"`{TIES_HEADER}`: the methods of the same protocol, commit and config whose paired pi_theta ACC "
        "difference to this row's holds 0 in its interval (every pair bootstrapped as the columns vs finetune). "
        "The columns after those are the per-seed metrics of the file (seed-level bootstrap, 4000 "
        "resamples, seed 0): ACC, BWT, FWT and forgetting are on the success matrix of the method's main "
        "test policy (GEM paper definitions, `llftc_bench/evaluation/metrics.py`; schema 1: LLfTC's combined "
        "test, rows 0..T); mean actions is the mean over "
        "tasks of the final row of the action matrix (failures count at max_actions); action ratio vs pi is "
        "mean actions over pi alone's (below 1: fewer actions); LLfTC tasks completed and LLfTC / pi actions are "
        "LLfTC's final row per run (tasks with success >= 0.5; LLfTC's mean "
        "actions over pi alone's in the same run, attempted actions, failures at the budget; the paper's claims "
        "like for like: section Claims of a paper-suite leaderboard); LIBERO FWT, NBT and AUC are LIBERO's curve "
        "metrics of the main policy (`llftc_bench/evaluation/libero.py`, one checkpoint per pass: defined when a "
        "cyclic run tested every task of every pass, `eval.every_cycle`). `n/a`: undefined in every seed; `(k/n seeds)`: "
        "defined in k of n seeds only. Sorted by protocol, then pi_theta ACC descending. Machine-readable numbers: "
        "`results.csv`.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "|".join("---" for _ in header) + "|",
    ]
    lines += ["| " + " | ".join(c) + " |" for c in cells]
    lines += [""] + identical_lines(rows)
    if suite is not None:
        lines += [""] + gate_lines(rows, suite)
    warnings = [w for r in rows for w in r.warnings]
    if warnings:
        lines += ["", "## Warnings", ""] + [f"- {w}" for w in warnings]
    lines += ["", "## Result files", ""]
    for r in rows:
        lines.append(
            f"- {r.method} / {r.protocol} / {r.config_hash} / {_short(r.git_commit)}: "
            + ", ".join(f"`{p}`" for p in r.runs)
        )
    readme = out_dir / "README.md"
    readme.write_text("\n".join(lines) + "\n")
    return csv_path, readme


# --------------------------------------------------------------------------- CLI


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m llftc_bench.leaderboard",
        description="Aggregate finished results.json files into leaderboards/results.csv and README.md.",
    )
    p.add_argument(
        "--runs",
        nargs="+",
        type=Path,
        default=None,
        help=f"folders searched for <run>/results.json (default: {DEFAULT_RUNS}, the committed result files)",
    )
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    p.add_argument("--suite", choices=SUITES, default=None,
                   help="the suite the runs measure: adds its learnability gates to the README (llftc_bench/cli/gates.py)")
    p.add_argument(
        "--wandb",
        choices=("disabled", "offline", "online"),
        default="disabled",
        help="also log the table as a wandb Table (default: disabled)",
    )
    p.add_argument(
        "--log-dir",
        type=Path,
        default=Path("runs"),
        help="where the wandb logger's run folder 'leaderboard' goes when --wandb is not disabled (default: runs)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status (errors go to stderr with status 2)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    runs = args.runs or [DEFAULT_RUNS]
    for flag, path in (("--out", args.out), ("--log-dir", args.log_dir)):
        blocker = not_a_folder(path)
        if blocker is not None and (flag == "--out" or args.wandb != "disabled"):
            print(f"llftc_bench.leaderboard: error: {flag} {path}: {blocker} is a file, not a folder; expected a "
                  "folder (created when missing). Fix: pass another path", file=sys.stderr)
            return 2
    try:
        rows = aggregate(collect(runs))
    except (TypeError, KeyError, IndexError, AttributeError) as err:  # a result file of odd values
        print(f"llftc_bench.leaderboard: error: a result file under {' '.join(map(str, runs))} holds values of "
              f"the wrong type ({type(err).__name__}: {err}); expected result files of llftc_bench.run. Fix: "
              "remove or re-run it", file=sys.stderr)
        return 2
    except (FileNotFoundError, ValueError) as err:
        print(f"llftc_bench.leaderboard: error: {err}", file=sys.stderr)
        return 2
    command = " ".join(["python -m llftc_bench.leaderboard", *map(shlex.quote, argv)]).strip()
    csv_path, readme = write(rows, args.out, command=command, suite=args.suite)
    if args.wandb != "disabled":
        from llftc_bench.outputs.loggers import RunLogger

        header, cells = table_rows(rows)
        log = RunLogger(args.log_dir, "leaderboard", {"runs": [str(r) for r in runs]}, wandb_mode=args.wandb)
        log.log_table("leaderboard", header, cells)
        log.close()
    print(f"wrote {csv_path} and {readme}: {len(rows)} row(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
