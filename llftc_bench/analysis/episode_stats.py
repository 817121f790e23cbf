"""The leaderboard's statistics from the per-episode test records of result files.

For a group of runs (one leaderboard row: the seeds of one method, protocol, config and
commit) :func:`episode_array` stacks pi_theta's per-episode outcomes of the summary
rows (the rows its ``metrics`` come from: the last pass of the cyclic protocol with
``pass_rows``, else rows 0..T) into ``(seeds, T + 1, T, episodes)``, episodes in the order
of their test seeds, so that seed ``s``, episode ``e`` of one method is the same test
episode as of another (the test seeds depend on the run's seed, the task and the episode
number only). Then:

- :func:`theta_stats`: ACC, BWT, plasticity, forgetting and FWT of pi_theta alone, each the
  mean over seeds with its 90% two-level bootstrap interval (seeds resampled, then episodes
  within seeds; :func:`~llftc_bench.evaluation.statistics.two_level_bootstrap`);
- :func:`paired_to` : a method's paired difference to another (finetune) on ACC and BWT
  over their common seeds (:func:`~llftc_bench.evaluation.statistics.paired_difference`);
- :func:`combined_difference`: the LLfTC combined test (Eq. 4) minus pi alone on the
  success of the last row, paired on the same test seeds;
- IQM (rliable) of the per-seed ACC and the probability of improvement over finetune on
  the per-seed, per-task final success.

A result file of schema 1 (one test episode per cell) works the same; its intervals then
rest on one episode per cell, and each row says so.
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from llftc_bench.evaluation import metrics as M
from llftc_bench.evaluation.statistics import (
    Interval,
    iqm,
    paired_difference,
    probability_of_improvement,
    two_level_bootstrap,
)
from llftc_bench.protocol.results import RunResults
from llftc_bench.protocol.schedule import TaskProtocol, TestRow

RESAMPLES = 2000
#: pi_theta's leaderboard metrics: key -> the function of a (T+1, T) success matrix
THETA_METRICS: dict[str, Callable[[np.ndarray], float]] = {
    "acc": M.acc, "bwt": M.bwt, "plasticity": M.plasticity, "forgetting": M.forgetting, "fwt": M.fwt}


def summary_rows(res: RunResults, policy: str, T: int) -> list[TestRow]:
    """The rows of ``policy``'s summary matrix in ``res`` (see the module docstring)."""
    p = (res.metrics_by_policy.get(policy) or {}).get("pass", 1)
    if res.meta.protocol != TaskProtocol.CYCLIC or p <= 1:
        return [TestRow(after=k) for k in range(T + 1)]
    e = p - 1
    row0 = TestRow(after=T) if e == 1 else TestRow(after=T, pass_=e - 1)
    return [row0, *(TestRow(after=k, pass_=e) for k in range(1, T + 1))]


def run_outcomes(res: RunResults, policy: str, rows: list[TestRow], T: int) -> np.ndarray | None:
    """(len(rows), T, E) 0/1 outcomes of ``policy`` in ``rows`` (episodes by test seed), None
    when a cell lacks episodes."""
    by: dict[tuple[TestRow, int], list[tuple[int, float]]] = {}
    for e in res.episodes:
        if e.phase == "test" and e.policy == policy and e.row in rows:
            by.setdefault((e.row, e.task), []).append((e.seed or 0, float(e.success)))
    cells = [[sorted(by.get((r, j), [])) for j in range(T)] for r in rows]
    E = min(len(c) for row in cells for c in row)
    if E == 0:
        return None
    return np.array([[[v for _, v in c[:E]] for c in row] for row in cells])


def episode_array(members: Sequence[RunResults], policy: str = "pi_theta") -> np.ndarray | None:
    """(seeds, T + 1, T, E) outcomes of ``policy`` in the summary rows, one run per seed;
    None when a run lacks them (e.g. a baseline without pi_theta)."""
    out = []
    for res in members:
        T = len(res.meta.task_order)
        a = run_outcomes(res, policy, summary_rows(res, policy, T), T)
        if a is None:
            return None
        out.append(a)
    E = min(a.shape[-1] for a in out)
    if len({a.shape[:-1] for a in out}) != 1:
        return None
    return np.stack([a[..., :E] for a in out])


def theta_stats(x: np.ndarray | None) -> dict[str, Interval | None]:
    """pi_theta's metrics with their two-level intervals (None: undefined, e.g. BWT with one task)."""
    out: dict[str, Interval | None] = {}
    for key, f in THETA_METRICS.items():
        if x is None or (key != "acc" and key != "plasticity" and x.shape[2] < 2):
            out[key] = None
        else:
            out[key] = two_level_bootstrap(x, f, n_resamples=RESAMPLES)
    return out


def _aligned(x: np.ndarray | None, seeds: list, y: np.ndarray | None, y_seeds: list
             ) -> tuple[np.ndarray, np.ndarray] | None:
    """``x`` and ``y`` on their common seeds (in ``seeds``' order) and common test episodes;
    None when either is missing, no seed is common, or their matrices differ in shape."""
    common = [s for s in seeds if s in y_seeds]
    if x is None or y is None or not common:
        return None
    a, b = x[[seeds.index(s) for s in common]], y[[y_seeds.index(s) for s in common]]
    E = min(a.shape[-1], b.shape[-1])
    a, b = a[..., :E], b[..., :E]
    return (a, b) if a.shape == b.shape else None


def paired_to(x: np.ndarray | None, seeds: list[int], y: np.ndarray | None, y_seeds: list[int]
              ) -> dict[str, Interval | None]:
    """``x`` minus ``y`` on ACC and BWT over their common seeds (paired by seed and test episode)."""
    pair = _aligned(x, seeds, y, y_seeds)
    if pair is None:
        return {"acc": None, "bwt": None}
    a, b = pair
    out = {"acc": paired_difference(a, b, M.acc, n_resamples=RESAMPLES)}
    out["bwt"] = paired_difference(a, b, M.bwt, n_resamples=RESAMPLES) if a.shape[2] > 1 else None
    return out


def acc_ties(groups: Sequence[tuple[np.ndarray | None, list[str]]]) -> list[list[int]]:
    """For each group (its outcomes and seed keys, as :func:`paired_to` takes them), the
    indices of the other groups it cannot be told apart from on pi_theta's ACC: their paired
    difference's interval holds 0. Each pair is bootstrapped once; unpaired groups (no common
    seed) are never ties."""
    out: list[list[int]] = [[] for _ in groups]
    for i, (x, xs) in enumerate(groups):
        for j in range(i + 1, len(groups)):
            pair = _aligned(x, xs, *groups[j])
            if pair is not None and not paired_difference(*pair, M.acc, n_resamples=RESAMPLES).distinguishable:
                out[i].append(j)
                out[j].append(i)
    return out


def last_row_of(res: RunResults, policy: str) -> TestRow | None:
    rows = [e.row for e in res.episodes if e.phase == "test" and e.policy == policy]
    return rows[-1] if rows else None


def combined_difference(members: Sequence[RunResults]) -> Interval | None:
    """LLfTC's combined test minus pi alone: mean success of the last row, paired by seed
    and test episode (pi is tested in row 0; nothing learned changes it)."""
    a, b = [], []
    for res in members:
        T = len(res.meta.task_order)
        last = last_row_of(res, "llftc")
        if last is None or last_row_of(res, "pi") is None:
            return None
        x = run_outcomes(res, "llftc", [last], T)
        y = run_outcomes(res, "pi", [TestRow.before_training()], T)
        if x is None or y is None:
            return None
        E = min(x.shape[-1], y.shape[-1])
        a.append(x[0, :, :E])
        b.append(y[0, :, :E])
    E = min(v.shape[-1] for v in a + b)
    A, B = np.stack([v[:, :E] for v in a]), np.stack([v[:, :E] for v in b])
    return paired_difference(A, B, np.mean, n_resamples=RESAMPLES)


#: a task is learned late when its final success exceeds its success right after its own training by this
LATE_MIN = 0.5


def per_task(x: np.ndarray | None, seed_keys: Sequence[str]) -> dict[str, tuple[float, float]]:
    """Per task and position, ``<task>@<j>`` (task ``j``, 1-based, of its run's order: ``seed_keys`` are
    ``seed/<json order>``): (mean R[j, j], mean R[T, j]) of pi_theta over the runs of ``x`` (``(runs,
    T + 1, T, E)``) that hold that task there, in order of position, then task. By position, not by task
    alone: a task trained first has every later task to learn from before the end, trained last it has
    none (its R[T, T] is its final), and a mean over both would hide the late learning of the first.
    Empty without per-episode records."""
    if x is None:
        return {}
    R = x.mean(axis=-1)
    T = R.shape[-1]
    by: dict[tuple[int, str], list[tuple[float, float]]] = {}
    for k, key in enumerate(seed_keys):
        order = json.loads(key.split("/", 1)[1])
        for j in range(T):
            by.setdefault((j + 1, str(order[j])), []).append((float(R[k, j + 1, j]), float(R[k, T, j])))
    return {f"{t}@{j}": (float(np.mean([a for a, _ in v])), float(np.mean([b for _, b in v])))
            for (j, t), v in sorted(by.items())}


def late_tasks(tasks: dict[str, tuple[float, float]]) -> list[str]:
    """The tasks of :func:`per_task` learned late: final minus just-trained success at least :data:`LATE_MIN`."""
    return [t for t, (trained, final) in tasks.items() if final - trained >= LATE_MIN - 1e-12]


@dataclass(frozen=True)
class Aggregates:
    """rliable's aggregates of one row: IQM of the per-seed ACC; P(this method > finetune)."""

    iqm_acc: float
    p_improvement: float


def aggregates(x: np.ndarray | None, y: np.ndarray | None) -> Aggregates:
    if x is None:
        return Aggregates(math.nan, math.nan)
    per_seed_acc = x.mean(axis=-1)[:, -1, :].mean(axis=1)
    p = math.nan
    if y is not None and y.shape[2] == x.shape[2]:
        p = probability_of_improvement(x.mean(axis=-1)[:, -1, :], y.mean(axis=-1)[:, -1, :])
    return Aggregates(iqm(per_seed_acc), p)


__all__ = ["Aggregates", "LATE_MIN", "THETA_METRICS", "late_tasks", "per_task", "aggregates", "combined_difference", "episode_array", "paired_to",
           "run_outcomes", "summary_rows", "theta_stats"]
