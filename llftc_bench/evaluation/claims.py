"""The paper's Table 2 claims, measured like for like on the test episodes of result records.

The paper (section 4.2, Table 2) tests LLfTC (the Eq. 4 lookahead over pi and pi_theta)
and pi alone (its RRT) once per scene after all training: LLfTC completes 3 of 5 scenes, and
"decreased the number of actions ... by more than 2 times". Its counts are executed actions
(section 3.4: a refused action is discarded and another picked), and the factor holds on its
three completed scenes only: (4 + 50 + 51) / (10 + 134 + 99) = 105/243 = 0.43; over all five,
failures at the budget of 200, it is 505/643 = 0.785.

From one run's test episodes (``phase == "test"``), task by task, episodes paired by test
seed (a test seed gives the same start in every row and policy):

- ``L``: the ``llftc`` policy in its last tested row (after all training);
- ``Z``: the ``llftc`` policy in row 0 (before any training);
- ``P``: the ``pi`` policy in row 0 (pi is fixed: nothing learned changes it).

A task is completed when its success over the cell's test episodes is at least
:data:`COMPLETED_MIN` (0.5). Executed actions of an episode are ``actions -
failed_actions`` (:func:`executed`); a failed episode counts the test budget
(:func:`budget_of`) in the all-tasks ratio. The claims (:data:`CLAIMS`), each per run,
then the mean over runs with its 90% interval: the action ratios two-level (runs resampled,
then test episodes within runs; paired: every array of a claim is resampled with the same
indices, :func:`~llftc_bench.evaluation.statistics.paired_statistic`), the tasks-completed
counts over runs only (a threshold statistic: its episode-level percentile interval is not
centred on it, :mod:`llftc_bench.evaluation.statistics`):

- tasks completed by L, by P and by Z; L minus P on tasks completed;
- L / P executed actions on the (task, test seed) pairs where both L and P complete: the
  sum of L's over the sum of P's within a run (the paper's 0.43 is one run's such ratio); a
  run (or a resample of its episodes) without such a pair has no ratio and is left out of
  the mean over runs (``skip_undefined`` of the statistic);
- L / P actions over all pairs, a failure counted at the budget (the paper's 0.785).

:func:`verdict` reads an interval against the paper's value. Pure functions of result
records (:class:`~llftc_bench.protocol.results.RunResults` or anything with its
``episodes`` and ``meta.config``); imports numpy and :mod:`llftc_bench.evaluation` only.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from llftc_bench.evaluation.statistics import (
    Interval,
    batched,
    paired_difference,
    paired_statistic,
    two_level_bootstrap,
)

#: a task counts as completed when its success over the cell's test episodes is at least this
COMPLETED_MIN = 0.5
#: the row key of the row before training
ROW0 = "0"
#: resamples of every claim's interval (the leaderboard's two-level columns use the same)
RESAMPLES = 2000


@dataclass(frozen=True)
class Claim:
    """One line of the claims table: ``key`` names the ``results.csv`` columns
    (``<key>_mean``, ``_low``, ``_high``); ``value`` is the paper's number and ``at_least``
    its side (True: the claim is a value at least it; False: below it)."""

    key: str
    claim: str
    paper: str
    value: float
    at_least: bool


CLAIMS: tuple[Claim, ...] = (
    Claim("llftc_tasks_completed", "tasks completed by LLfTC (Eq. 4), after all training",
          "3 of 5 (Table 2)", 3.0, True),
    Claim("pi_tasks_completed", "tasks completed by pi alone", "3 of 5 (Table 2, RRT column)", 3.0, True),
    Claim("llftc_row0_tasks_completed", "tasks completed by LLfTC before training (row 0)",
          "3 of 5 (LLfTC's, after training)", 3.0, True),
    Claim("llftc_minus_pi_tasks_completed", "LLfTC - pi alone, tasks completed", "0 (3 - 3, Table 2)", 0.0, True),
    Claim("llftc_pi_actions_both_completed", "LLfTC / pi executed actions, on the pairs both complete",
          "0.43 = (4+50+51) / (10+134+99)", 105 / 243, False),
    Claim("llftc_pi_actions_all", "LLfTC / pi executed actions, all tasks, a failure at the budget",
          "0.785 = 505 / 643", 505 / 643, False),
)


def executed(episode) -> int:
    """The actions ``episode`` executed: ``actions - failed_actions`` (a refused action is
    counted in ``actions`` and in ``failed_actions``; the paper discards it). ValueError
    naming the episode when either count is missing."""
    if episode.actions is None or episode.failed_actions is None:
        raise ValueError(f"test episode of task {episode.task}, seed {episode.seed} ({episode.policy}) has "
                         f"actions={episode.actions!r}, failed_actions={episode.failed_actions!r}; expected two "
                         "counts (result files of llftc_bench.run record both). Fix: re-run the result file")
    return int(episode.actions) - int(episode.failed_actions)


def budget_of(config: dict) -> int:
    """The test episodes' action budget of a run's ``config``: ``eval.max_actions``, else
    ``env.max_actions`` (what a failed test episode counts)."""
    budget = (config.get("eval") or {}).get("max_actions") or (config.get("env") or {}).get("max_actions")
    if not isinstance(budget, int | float) or budget < 1:
        raise ValueError(f"config's eval.max_actions / env.max_actions is {budget!r}; expected the test budget, a "
                         "whole number >= 1. Fix: read a result file of llftc_bench.run, whose config has it")
    return int(budget)


def _key(row) -> str | None:
    return None if row is None else str(getattr(row, "key", row))


def _cells(res, policy: str, row: str, T: int) -> list[dict[int, object]] | None:
    by: list[dict[int, object]] = [{} for _ in range(T)]
    for e in res.episodes:
        if e.phase == "test" and e.policy == policy and _key(e.row) == row and 0 <= e.task < T:
            by[e.task][e.seed] = e
    return by if all(by) else None


def run_arrays(res) -> dict[str, np.ndarray] | None:
    """One run's per-episode arrays, each ``(T, E)``, episodes in test-seed order: success
    (``L_s``, ``Z_s``, ``P_s``) and executed actions (``L_x``, ``P_x``) of L, Z and P (see
    the module docstring), and ``budget``; None when the run did not test llftc and pi."""
    T = len(res.meta.task_order)
    last = [_key(e.row) for e in res.episodes if e.phase == "test" and e.policy == "llftc"]
    if not last or T == 0:
        return None
    cells = {"L": _cells(res, "llftc", last[-1], T), "Z": _cells(res, "llftc", ROW0, T),
             "P": _cells(res, "pi", ROW0, T)}
    if any(c is None for c in cells.values()):
        return None
    seeds = [sorted(set(cells["L"][j]) & set(cells["Z"][j]) & set(cells["P"][j])) for j in range(T)]
    E = min(len(s) for s in seeds)
    if E == 0:
        return None
    out: dict[str, np.ndarray] = {}
    for name, c in cells.items():
        eps = [[c[j][s] for s in seeds[j][:E]] for j in range(T)]
        out[f"{name}_s"] = np.array([[float(e.success) for e in row] for row in eps])
        if name != "Z":
            out[f"{name}_x"] = np.array([[float(executed(e)) for e in row] for row in eps])
    out["budget"] = np.full((T, E), float(budget_of(res.meta.config)))
    return out


def _completed_batched(m: np.ndarray) -> np.ndarray:
    return (np.asarray(m) >= COMPLETED_MIN).sum(axis=-1).astype(float)


def _ratio_batched(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    den = b.sum(axis=-1)
    return np.where(den > 0, a.sum(axis=-1) / np.where(den > 0, den, 1.0), math.nan)


@batched(_completed_batched)
def completed(m: np.ndarray) -> float:
    """Tasks completed in one run's success cell means ``m`` (shape ``(T,)``)."""
    return float(np.sum(np.asarray(m) >= COMPLETED_MIN))


@batched(_ratio_batched)
def ratio(a: np.ndarray, b: np.ndarray) -> float:
    """``sum(a) / sum(b)`` of one run's cell means; nan when ``sum(b)`` is 0 (no pair)."""
    den = float(np.sum(b))
    return float(np.sum(a)) / den if den > 0 else math.nan


def measure(results: Sequence, n_resamples: int = RESAMPLES) -> dict[str, Interval]:
    """Every claim of :data:`CLAIMS` on ``results`` (one leaderboard row's runs: the seeds
    and task orders of one config), each the mean over runs with its interval. Empty when a
    run lacks the llftc or pi tests, or the runs differ in tasks."""
    arrays = [run_arrays(r) for r in results]
    if not arrays or any(a is None for a in arrays) or len({a["L_s"].shape[0] for a in arrays}) != 1:
        return {}
    E = min(a["L_s"].shape[1] for a in arrays)
    x = {k: np.stack([a[k][:, :E] for a in arrays]) for k in arrays[0]}
    both = x["L_s"] * x["P_s"]
    all_l = np.where(x["L_s"] > 0, x["L_x"], x["budget"])
    all_p = np.where(x["P_s"] > 0, x["P_x"], x["budget"])
    kw = {"n_resamples": n_resamples}
    runs_only = {**kw, "resample_episodes": False}  # threshold statistics: runs only (module docstring)
    return {
        "llftc_tasks_completed": two_level_bootstrap(x["L_s"], completed, **runs_only),
        "pi_tasks_completed": two_level_bootstrap(x["P_s"], completed, **runs_only),
        "llftc_row0_tasks_completed": two_level_bootstrap(x["Z_s"], completed, **runs_only),
        "llftc_minus_pi_tasks_completed": paired_difference(x["L_s"], x["P_s"], completed, **runs_only),
        "llftc_pi_actions_both_completed": paired_statistic([both * x["L_x"], both * x["P_x"]], ratio,
                                                            skip_undefined=True, **kw),
        "llftc_pi_actions_all": paired_statistic([all_l, all_p], ratio, **kw),
    }


def verdict(iv: Interval | None, claim: Claim) -> str:
    """``reproduced`` when the interval clears the paper's value on the claimed side
    (``at_least``: low >= value; else: high < value), ``not reproduced`` when it lies wholly
    on the other side, ``not told apart`` when it holds the value; ``not measured`` when
    there is no interval or it is undefined (a resample without a pair both complete)."""
    if iv is None or not all(math.isfinite(v) for v in (iv.value, iv.low, iv.high)):
        return "not measured"
    v = claim.value
    if (iv.low >= v) if claim.at_least else (iv.high < v):
        return "reproduced"
    if (iv.high < v) if claim.at_least else (iv.low >= v):
        return "not reproduced"
    return "not told apart"


__all__ = ["CLAIMS", "COMPLETED_MIN", "Claim", "RESAMPLES", "completed", "executed", "measure", "ratio",
           "run_arrays", "budget_of", "verdict"]
