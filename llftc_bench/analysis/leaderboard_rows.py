"""The leaderboard's rows: finished result files grouped and aggregated (:mod:`llftc_bench.cli.leaderboard`
writes them out).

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
pi_theta's columns come from the per-episode records (:mod:`llftc_bench.analysis.episode_stats`),
the paper's claims from them too (:mod:`llftc_bench.evaluation.claims`); rows whose runs are
identical to another row's are marked (:mod:`llftc_bench.analysis.identical`).
"""
from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from llftc_bench.analysis import identical
from llftc_bench.analysis.episode_stats import (
    Aggregates,
    acc_ties,
    aggregates,
    combined_difference,
    episode_array,
    paired_to,
    per_task,
    theta_stats,
)
from llftc_bench.analysis.run_counts import UNPAIRED_KEYS, RunCounts, count, group_key, order_key, pairing_of
from llftc_bench.analysis.table2 import table2
from llftc_bench.evaluation import claims
from llftc_bench.evaluation.statistics import Interval, bootstrap_interval
from llftc_bench.protocol.results import RunResults, read_results

__all__ = ["BASELINE", "METRICS", "Memory", "Row", "RunCounts", "Stat", "UNPAIRED_KEYS", "aggregate", "collect",
           "collect_all", "kept_offered"]

DEFAULT_RUNS = Path("leaderboards/runs")
#: the method every other is compared with (paired differences, probability of improvement)
BASELINE = "finetune"

METRICS: tuple[tuple[str, str, int], ...] = (
    ("acc", "ACC", 2),
    ("bwt", "BWT", 2),
    ("fwt", "FWT", 2),
    ("forgetting", "forgetting", 2),
    ("mean_actions", "mean actions", 1),
    ("action_ratio_vs_pi", "action ratio vs pi", 2),
    ("llftc_completed", "LLfTC tasks completed", 1),
    ("llftc_action_ratio", "LLfTC / pi actions", 2),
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


@dataclass(frozen=True)
class Memory:
    """A row's shared buffer: ``capacity`` entries over all tasks (or of each, ``per_task``), kept by
    ``selection``; ``capacity`` None: unbounded (joint's), every pair kept."""

    capacity: int | None
    per_task: bool
    selection: str

    @property
    def label(self) -> str:
        """E.g. ``300 b``, ``2000/task b``, ``unbounded``."""
        if self.capacity is None:
            return "unbounded"
        return f"{self.capacity}{'/task' if self.per_task else ''} {self.selection}"

    @classmethod
    def of(cls, res: RunResults) -> Memory:
        buf = res.meta.config.get("buffer") or {}
        cap = buf.get("capacity", 0)
        return cls(None if cap is None else int(cap), bool(buf.get("per_task", False)), str(buf.get("selection", "b")))


def kept_offered(res: RunResults) -> list[float] | None:
    """kept / offered per task position of ``res`` (nan where nothing was offered); None without ``buffer_stats``."""
    stats = res.buffer_stats
    if not stats or "kept" not in stats or "offered" not in stats:
        return None
    return [k / o if o else math.nan for k, o in zip(stats["kept"], stats["offered"], strict=True)]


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
    memory: Memory = field(default_factory=lambda: Memory(0, False, "b"))
    #: per run (in ``runs`` order), kept / offered of each task position of its order (nan where nothing was
    #: offered); empty for result files without ``buffer_stats``
    kept_offered: list[list[float]] = field(default_factory=list, repr=False)

    @property
    def kept_offered_mean(self) -> list[float]:
        """kept / offered per task position, the mean over the runs where it is defined (nan: none)."""
        if not self.kept_offered:
            return []
        x = np.array(self.kept_offered, dtype=float)
        with np.errstate(invalid="ignore"):
            return [float(np.nanmean(c)) if np.isfinite(c).any() else math.nan for c in x.T]
    #: the paper's Table 2 claims (:mod:`llftc_bench.evaluation.claims`); empty: LLfTC or pi not tested
    claims: dict[str, Interval] = field(default_factory=dict)
    #: per run (in ``seed_keys`` order), its episodes' digest (:func:`llftc_bench.analysis.identical.fingerprint`)
    fingerprints: list = field(default_factory=list, repr=False)
    method_stats: dict[str, float] = field(default_factory=dict)  # summed over the runs
    identical_to: list[str] = field(default_factory=list)  # methods of its pairing with identical runs
    #: launched, finished, diverged and missing runs (:mod:`llftc_bench.analysis.run_counts`); None: every run
    #: finished, as far as the result files given to :func:`aggregate` tell
    counts: RunCounts | None = None
    #: per task name: pi_theta's (R[j, j], R[T, j]), means over the runs (:func:`~llftc_bench.analysis.episode_stats.per_task`)
    tasks: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def run_counts(self) -> RunCounts:
        return self.counts or RunCounts(len(self.seeds), len(self.seeds))

    @property
    def acc(self) -> float:
        t = self.theta.get("acc")
        return t.value if t is not None else self.stats["acc"].mean


# --------------------------------------------------------------------------- collect


def collect(paths: Sequence[Path | str]) -> list[RunResults]:
    """Every finished result under each folder of ``paths`` (``**/results.json``), read by
    :func:`llftc_bench.protocol.results.read_results` (schema 1 and 2; ``path`` is the file
    as found under the given folder): :func:`collect_all` without the files whose ``status``
    is not ``"finished"``."""
    return [r for r in collect_all(paths) if r.finished]


def collect_all(paths: Sequence[Path | str]) -> list[RunResults]:
    """Every result file under each folder of ``paths``, whatever its ``status`` (the runs a row
    launched, :mod:`llftc_bench.analysis.run_counts`).

    A folder that does not exist, or holds no finished result, raises ``FileNotFoundError``
    naming it; a file that is not valid JSON or lacks a needed key raises ``ValueError`` naming it.
    """
    out: list[RunResults] = []
    for folder in map(Path, paths):
        if not folder.is_dir():
            raise FileNotFoundError(
                f"runs folder {str(folder)!r} does not exist or is not a folder; expected a folder holding "
                f"<run>/results.json files. Fix: pass --runs with an existing folder (default {DEFAULT_RUNS})."
            )
        files = sorted(folder.rglob("results.json"))
        found = [read_results(f) for f in files]  # ResultsError is a ValueError naming the file
        if not any(r.finished for r in found):
            raise FileNotFoundError(
                f"runs folder {str(folder)!r} holds no finished result: {len(files)} results.json file(s), "
                f"{len(files)} not finished (status != 'finished'). Expected at least one "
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
        # the paper's Table 2 claims, on LLfTC's final row (n/a where LLfTC was not tested)
        **{f"llftc_{k}": v for k, v in table2(res).items()},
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
        0 if row.run_counts.complete else 1,  # a row with a run diverged or missing is not ranked
        0 if math.isfinite(acc) else 1,
        -acc if math.isfinite(acc) else 0.0,
        row.method,
        row.config_hash,
        row.git_commit,
    )


def aggregate(results: Sequence[RunResults], every: Sequence[RunResults] | None = None) -> list[Row]:
    """Group finished results by (method, protocol, config_hash, git_commit); one :class:`Row` each,
    sorted by protocol, complete rows first (:mod:`llftc_bench.analysis.run_counts`), then ACC
    descending. ``every``: the result files of any status the runs folders hold (:func:`collect_all`),
    which count each row's launched, diverged and missing runs; None: ``results`` alone. Raises
    ``ValueError`` on a duplicate (same seed and task order twice in one group), naming both files."""
    results = [r for r in results if r.finished]
    counts = count(list(every) if every is not None else results)
    groups: dict[tuple[str, str, str, str], list[RunResults]] = {}
    for res in results:
        groups.setdefault(group_key(res), []).append(res)

    def path(r: RunResults) -> str:
        return "?" if r.path is None else str(r.path)

    order = order_key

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
        ratios = [kept_offered(r) for r in members]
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
                pairing=pairing_of(members[0]),
                outcomes=x,
                seed_keys=[f"{r.meta.seed}/{order(r)}" for r in members],
                memory=Memory.of(members[0]),
                kept_offered=[] if any(k is None for k in ratios) else ratios,
                claims=claims.measure(members),
                fingerprints=[identical.fingerprint(r) for r in members],
                method_stats=identical.summed_stats(members),
                counts=counts[(method, protocol, chash, commit)],
                tasks=per_task(x, [f"{r.meta.seed}/{order(r)}" for r in members]),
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
    identical.mark(rows)
    return sorted(rows, key=_sort_key)
