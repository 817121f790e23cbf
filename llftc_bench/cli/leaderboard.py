"""Leaderboard: finished ``results.json`` files -> ``leaderboards/results.csv`` and ``README.md``.

Run ``python -m llftc_bench.leaderboard [--runs DIR ...] [--out leaderboards]
[--wandb disabled|offline|online]``. Result files are read through
:func:`llftc_bench.protocol.results.read_results` (schema 1 and 2). The default ``--runs`` is ``leaderboards/runs`` (the
committed result files) and nothing else, so the committed tables regenerate from the
committed files alone.

Grouping (decision): one row per ``(method, protocol, config_hash, git_commit)``. The
commit is part of the key, so runs of different configs OR different code are never
averaged together; the price is that re-running one seed on a newer commit makes a new
row, which is the honest outcome (re-run all seeds of a row on one commit). Package
versions are not in the key; when they differ inside a row the README lists a warning.
Two results of one group with the same seed and task order are an error (a duplicate
would count one seed twice).

Numbers: each metric is the mean over the group's results (one per seed) and the 90%
percentile-bootstrap interval of that mean (:func:`bootstrap_interval`, 4000 resamples,
seed 0: deterministic). ``mean actions`` is, per result, the mean over tasks of
``metrics.mean_actions``. A metric that is ``null`` in some results (undefined, e.g.
BWT with one task, or no pi-alone run for the action ratio) is averaged over the results
where it is defined and the cell says ``(k/n seeds)``; ``null`` everywhere shows ``n/a``.

Outputs: ``results.csv`` has machine-readable columns (``<metric>_mean``, ``_low``,
``_high``, full precision; empty = undefined) for plots and scripts; ``README.md`` has
the formatted table (``0.60 [0.40, 0.80]``), the command that generated it and no date,
so regenerating from the same files gives the same bytes. Rows are sorted by protocol,
then ACC descending (undefined last), then method, config hash, commit.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shlex
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from llftc_bench.cli.episode_stats import (
    Aggregates,
    acc_ties,
    aggregates,
    combined_difference,
    episode_array,
    paired_to,
    theta_stats,
)
from llftc_bench.cli.gates import SUITES, gate_lines
from llftc_bench.config.validate import not_a_folder
from llftc_bench.evaluation.statistics import Interval, bootstrap_interval
from llftc_bench.protocol.results import RunResults, read_results

__all__ = ["Row", "Stat", "METRICS", "collect", "aggregate", "write", "main", "DEFAULT_RUNS", "DEFAULT_OUT"]

DEFAULT_RUNS = Path("leaderboards/runs")
#: config keys that do not keep two rows from pairing (the method, and what does not change the numbers)
UNPAIRED_KEYS = frozenset({"method", "run_name", "seed", "output", "wandb", "checkpoint_every", "video", "resume",
                           "overwrite"})
#: the method every other is compared with (paired differences, probability of improvement)
BASELINE = "finetune"
DEFAULT_OUT = Path("leaderboards")

METRICS: tuple[tuple[str, str, int], ...] = (
    ("acc", "ACC", 2),
    ("bwt", "BWT", 2),
    ("fwt", "FWT", 2),
    ("forgetting", "forgetting", 2),
    ("mean_actions", "mean actions", 1),
    ("action_ratio_vs_pi", "action ratio vs pi", 2),
    ("theta_acc", "pi_theta ACC (file metrics)", 2),
    ("theta_bwt", "pi_theta BWT (file metrics)", 2),
    ("theta_forgetting", "pi_theta forgetting (file metrics)", 2),
    ("libero_fwt", "LIBERO FWT", 2),
    ("libero_nbt", "LIBERO NBT", 2),
    ("libero_auc", "LIBERO AUC", 2),
    ("wall_time_s", "wall time (s)", 1),
    ("peak_rss_mb", "peak memory (MB)", 0),
)
"""The leaderboard's metric columns: (key, README header, README decimals)."""


@dataclass(frozen=True)
class Stat:
    """Mean and 90% bootstrap interval of one metric over a group's results.
    ``n_defined`` of ``n`` results had the metric; all three numbers are nan when 0."""

    mean: float
    low: float
    high: float
    n_defined: int
    n: int

    def format(self, decimals: int) -> str:
        if self.n_defined == 0:
            return "n/a"
        f = f"{{:.{decimals}f}}"
        s = f"{f.format(self.mean)} [{f.format(self.low)}, {f.format(self.high)}]"
        if self.n_defined < self.n:
            s += f" ({self.n_defined}/{self.n} seeds)"
        return s


@dataclass
class Row:
    """One leaderboard row: a (method, protocol, config_hash, git_commit) group."""

    method: str
    protocol: str
    config_hash: str
    git_commit: str
    seeds: list[int]
    task_orders: int
    stats: dict[str, Stat]
    runs: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    #: pi_theta alone, from the per-episode records: two-level intervals (None: undefined)
    theta: dict[str, Interval | None] = field(default_factory=dict)
    episodes: int = 0  # test episodes per cell behind ``theta`` (0: no per-episode records)
    vs_finetune: dict[str, Interval | None] = field(default_factory=dict)
    combined: Interval | None = None  # the LLfTC combined test minus pi alone, last row's success
    agg: Aggregates = field(default_factory=lambda: Aggregates(math.nan, math.nan))
    pairing: str = ""  # how the row pairs with finetune (its seeds and config minus the method)
    ties: list[str] = field(default_factory=list)  # methods of its pairing it cannot be told from on ACC
    outcomes: np.ndarray | None = field(default=None, repr=False)
    seed_keys: list[str] = field(default_factory=list, repr=False)

    @property
    def acc(self) -> float:
        t = self.theta.get("acc")
        return t.value if t is not None else self.stats["acc"].mean


# --------------------------------------------------------------------------- collect


def collect(paths: Sequence[Path | str]) -> list[RunResults]:
    """Every finished result under each folder of ``paths`` (``**/results.json``), read by
    :func:`llftc_bench.protocol.results.read_results` (schema 1 and 2; ``path`` is the file
    as found under the given folder).

    Results whose ``status`` is not ``"finished"`` are skipped. A folder that does not
    exist, or holds no finished result, raises ``FileNotFoundError`` naming it; a file that
    is not valid JSON or lacks a needed key raises ``ValueError`` naming it.
    """
    out: list[RunResults] = []
    for folder in map(Path, paths):
        if not folder.is_dir():
            raise FileNotFoundError(
                f"runs folder {str(folder)!r} does not exist or is not a folder; expected a folder holding "
                f"<run>/results.json files. Fix: pass --runs with an existing folder (default {DEFAULT_RUNS})."
            )
        files = sorted(folder.rglob("results.json"))
        found, skipped = [], 0
        for f in files:
            res = read_results(f)  # ResultsError is a ValueError naming the file
            if not res.finished:
                skipped += 1
                continue
            found.append(res)
        if not found:
            raise FileNotFoundError(
                f"runs folder {str(folder)!r} holds no finished result: {len(files)} results.json file(s), "
                f"{skipped} not finished (status != 'finished'). Expected at least one "
                f"<run>/results.json with status 'finished'. Fix: let the runs finish, or pass another --runs folder."
            )
        out.extend(found)
    return out


# --------------------------------------------------------------------------- aggregate


def _num(v) -> float:
    """JSON number or null -> float (null -> nan)."""
    if v is None:
        return math.nan
    return float(v)


def _values(res: RunResults) -> dict[str, float]:
    """The leaderboard's numbers of ``res``; ValueError naming its file when one is not a number."""
    try:
        return _numbers(res)
    except (TypeError, ValueError, AttributeError) as e:
        raise ValueError(f"{res.path}: a metric is not a number ({type(e).__name__}: {e}); expected a result "
                         "file of llftc_bench.run. Fix: re-run or remove it") from None


def _numbers(res: RunResults) -> dict[str, float]:
    m = res.metrics
    theta = res.metrics_by_policy.get("pi_theta") or {}
    ma = m.get("mean_actions")
    if isinstance(ma, list):
        xs = [_num(v) for v in ma]
        mean_actions = float(np.mean(xs)) if xs and all(math.isfinite(x) for x in xs) else math.nan
    else:
        mean_actions = _num(ma)
    return {
        "acc": _num(m.get("acc")),
        "bwt": _num(m.get("bwt")),
        "fwt": _num(m.get("fwt")),
        "forgetting": _num(m.get("forgetting")),
        "mean_actions": mean_actions,
        "action_ratio_vs_pi": _num(m.get("action_ratio_vs_pi")),
        # pi_theta alone (greedy), where forgetting shows: the main test also uses pi, which never forgets
        "theta_acc": _num(theta.get("acc")),
        "theta_bwt": _num(theta.get("bwt")),
        "theta_forgetting": _num(theta.get("forgetting")),
        # LIBERO's curve metrics of the main policy (results.json "libero"; n/a unless every row was tested)
        "libero_fwt": _num(res.libero.get("fwt")),
        "libero_nbt": _num(res.libero.get("nbt")),
        "libero_auc": _num(res.libero.get("auc")),
        "wall_time_s": _num(res.wall_time_s),
        "peak_rss_mb": _num(res.peak_rss_mb),
    }


def _stat(values: list[float]) -> Stat:
    defined = [v for v in values if math.isfinite(v)]
    if not defined:
        return Stat(math.nan, math.nan, math.nan, 0, len(values))
    low, high = bootstrap_interval(defined)
    return Stat(float(np.mean(defined)), low, high, len(defined), len(values))


def _sort_key(row: Row):
    acc = row.acc
    return (
        row.protocol,
        0 if math.isfinite(acc) else 1,
        -acc if math.isfinite(acc) else 0.0,
        row.method,
        row.config_hash,
        row.git_commit,
    )


def aggregate(results: Sequence[RunResults]) -> list[Row]:
    """Group results by (method, protocol, config_hash, git_commit); one :class:`Row` each,
    sorted by protocol, then ACC descending. Raises ``ValueError`` on a duplicate
    (same seed and task order twice in one group), naming both files."""
    groups: dict[tuple[str, str, str, str], list[RunResults]] = {}
    for res in results:
        m = res.meta
        groups.setdefault((m.method, m.protocol, m.config_hash, m.git_commit or "unknown"), []).append(res)

    def path(r: RunResults) -> str:
        return "?" if r.path is None else str(r.path)

    def order(r: RunResults) -> str:
        return json.dumps(r.meta.task_order)

    rows = []
    for (method, protocol, chash, commit), members in groups.items():
        members = sorted(members, key=lambda r: (r.meta.seed, order(r), "" if r.path is None else str(r.path)))
        seen: dict[tuple, str] = {}
        for r in members:
            k = (r.meta.seed, order(r))
            if k in seen:
                raise ValueError(
                    f"{path(r)} and {seen[k]} are both method={method}, protocol={protocol}, "
                    f"config_hash={chash}, commit={commit}, seed={k[0]}, task_order={k[1]}; a duplicate would count "
                    f"one seed twice. Fix: remove one of the two result files."
                )
            seen[k] = path(r)
        vals = [_values(r) for r in members]
        stats = {key: _stat([v[key] for v in vals]) for key, _, _ in METRICS}
        warnings = []
        versions = {json.dumps(r.meta.versions, sort_keys=True) for r in members}
        if len(versions) > 1:
            warnings.append(
                f"{method}/{protocol}/{chash}: package versions differ between its {len(members)} results "
                f"({'; '.join(sorted(versions))})"
            )
        x = episode_array(members)
        config = {k: v for k, v in members[0].meta.config.items() if k not in UNPAIRED_KEYS}
        config["scenes"] = sorted(map(str, config.get("scenes") or []))  # a row holds every task order
        config["tasks"] = sorted(map(str, config.get("tasks") or []))
        rows.append(
            Row(
                method=method,
                protocol=protocol,
                config_hash=chash,
                git_commit=commit,
                seeds=[r.meta.seed for r in members],
                task_orders=len({order(r) for r in members}),
                stats=stats,
                runs=[path(r) for r in members],
                warnings=warnings,
                theta=theta_stats(x),
                episodes=0 if x is None else int(x.shape[-1]),
                combined=combined_difference(members),
                pairing=json.dumps([protocol, commit, config], sort_keys=True),
                outcomes=x,
                seed_keys=[f"{r.meta.seed}/{order(r)}" for r in members],
            )
        )
    for r in rows:  # paired to finetune of the same protocol, commit and config but the method
        base = next((b for b in rows if b.method == BASELINE and b.pairing == r.pairing), None)
        if base is None or r is base:
            r.vs_finetune = {"acc": None, "bwt": None}
            r.agg = aggregates(r.outcomes, None)
        else:
            r.vs_finetune = paired_to(r.outcomes, r.seed_keys, base.outcomes, base.seed_keys)
            r.agg = aggregates(r.outcomes, base.outcomes)
    for pairing in {r.pairing for r in rows}:  # every pair of methods, paired by seed and episode
        same = [r for r in rows if r.pairing == pairing]
        for r, tied in zip(same, acc_ties([(r.outcomes, r.seed_keys) for r in same]), strict=True):
            r.ties = sorted(same[j].method for j in tied)
    return sorted(rows, key=_sort_key)


# --------------------------------------------------------------------------- write

#: pi_theta alone from the per-episode records: (key, README header)
THETA_COLUMNS = (("acc", "pi_theta ACC"), ("bwt", "pi_theta BWT"), ("plasticity", "pi_theta plasticity"),
                 ("forgetting", "pi_theta forgetting"), ("fwt", "pi_theta FWT"))
#: the paired columns: (key, README header)
PAIRED_COLUMNS = (("acc_vs_finetune", "ACC - finetune"), ("bwt_vs_finetune", "BWT - finetune"),
                  ("llftc_vs_pi", "LLfTC - pi (success)"))

CSV_COLUMNS = ["method", "protocol", "config_hash", "git_commit", "seeds", "task_orders", "episodes_per_cell"] + [
    f"theta_{key}_{part}" for key, _ in THETA_COLUMNS for part in ("mean", "low", "high")
] + [f"{key}_{part}" for key, _ in PAIRED_COLUMNS for part in ("mean", "low", "high")] + [
    "iqm_acc", "p_improvement_vs_finetune", "acc_ties"] + [
    f"{key}_{part}" for key, _, _ in METRICS for part in ("mean", "low", "high")
]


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
    ``suite`` adds that suite's learnability gates (:mod:`llftc_bench.cli.gates`)."""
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
        "mean actions over pi alone's (below 1: fewer actions); LIBERO FWT, NBT and AUC are LIBERO's curve "
        "metrics of the main policy (`llftc_bench/evaluation/libero.py`, one checkpoint per pass: defined when a "
        "cyclic run tested every task of every pass, `eval.every_cycle`). `n/a`: undefined in every seed; `(k/n seeds)`: "
        "defined in k of n seeds only. Sorted by protocol, then pi_theta ACC descending. Machine-readable numbers: "
        "`results.csv`.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "|".join("---" for _ in header) + "|",
    ]
    lines += ["| " + " | ".join(c) + " |" for c in cells]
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
