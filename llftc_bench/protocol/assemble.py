"""A run's results from its episodes so far: the matrices, and the metrics once it is done.

:func:`assemble` turns a :class:`RunProgress` (typed data: the schedule, the episodes, the
plan and the run's counters, made by the trainer) into
:class:`~llftc_bench.protocol.results.RunResults`: the matrices (a cell is the mean over its
test episodes; a failed episode counts ``max_actions`` actions; policies of
:data:`~llftc_bench.protocol.plan.FIXED_POLICIES` are tested in row 0 and repeated) and, once
the schedule is done, the metrics (:mod:`llftc_bench.evaluation.metrics`).
"""
from __future__ import annotations

import math
import resource
from dataclasses import dataclass
from typing import Any

import numpy as np

from llftc_bench.evaluation.metrics import all_metrics
from llftc_bench.evaluation.statistics import wilson_interval
from llftc_bench.protocol.plan import FIXED_POLICIES, TestPlan
from llftc_bench.protocol.results import EpisodeRecord, Matrix, PolicyResults, Row, RunMeta, RunResults
from llftc_bench.protocol.schedule import Step, TaskProtocol, TestRow, TestStep, tested_rows


def policy_results(episodes: list[EpisodeRecord], policy: str, n_tasks: int, rows: list[TestRow],
                   max_actions: int) -> PolicyResults:
    """``policy``'s matrices from the test episodes so far (see the module docstring);
    ``rows`` are the schedule's test rows in order."""
    by: dict[tuple[TestRow, int], list[EpisodeRecord]] = {}
    for rec in episodes:
        if rec.phase == "test" and rec.policy == policy:
            by.setdefault((rec.row, rec.task), []).append(rec)
    first = TestRow.before_training()
    samples: dict[TestRow, list[dict[str, Any] | None]] = {}
    for row in rows:  # the cells this policy was tested in (before the copies of a fixed policy)
        recs = [by.get((row, j)) for j in range(n_tasks)]
        if any(recs):
            samples[row] = [None if not r else cell_sample(r) for r in recs]
    if policy in FIXED_POLICIES:  # tested once, the same in every row
        for row in [*(TestRow(after=r) for r in range(n_tasks + 1)), *rows]:
            for j in range(n_tasks):
                if (first, j) in by:
                    by.setdefault((row, j), by[(first, j)])

    def cells(row: TestRow) -> tuple[Row, Row]:
        s, a = [], []
        for j in range(n_tasks):
            recs = by.get((row, j))
            s.append(sum(r.success for r in recs) / len(recs) if recs else None)
            a.append(sum(r.actions if r.success else max_actions for r in recs) / len(recs) if recs else None)
        return s, a

    first_pass = [cells(TestRow(after=r)) for r in range(n_tasks + 1)]
    later = {row: cells(row) for row in rows if not row.first_pass}
    final = TestRow.after_all_training()
    if rows:  # no final row: the last row tested
        later.setdefault(final, cells(rows[-1]))
    return PolicyResults([s for s, _ in first_pass], [a for _, a in first_pass], later, samples)


def cell_sample(recs: list[EpisodeRecord]) -> dict[str, Any]:
    """A cell's sample: its test episodes ``n``, ``successes`` and the 95% Wilson interval."""
    k = sum(bool(r.success) for r in recs)
    low, high = wilson_interval(k, len(recs))
    return {"n": len(recs), "successes": k, "wilson": [round(low, 6), round(high, 6)]}


def pass_matrices(m: PolicyResults, n_tasks: int, epochs: int) -> dict[int, tuple[Matrix, Matrix]]:
    """The (T+1, T) success and action matrices of every pass of the cyclic protocol whose
    rows were all tested (pass e, 0-based): row 0 is the row before the pass (before
    training for pass 0, else the row after pass e - 1: ``T`` or ``c<e-1>.T``), row k the
    row after task k of the pass (``k`` for pass 0, else ``c<e>.<k>``)."""
    def row(e: int, k: int) -> TestRow:
        return TestRow(after=k) if e == 0 else TestRow(after=k, pass_=e)

    def cells(r: TestRow) -> tuple[Row, Row] | None:
        if (not r.first_pass and r not in m.later) or (r.first_pass and r.after >= len(m.success)):
            return None
        sr, ar = m.row(r)
        return None if any(v is None for v in sr) or any(v is None for v in ar) else (sr, ar)

    out = {}
    for e in range(epochs):
        got = [cells(TestRow.before_training() if e == 0 else row(e - 1, n_tasks))]
        got += [cells(row(e, k)) for k in range(1, n_tasks + 1)]
        if all(g is not None for g in got):
            out[e] = ([g[0] for g in got], [g[1] for g in got])
    return out


def _complete(M: Matrix) -> bool:
    return bool(M) and all(v is not None for r in M for v in r)


def _final_only(m: PolicyResults, pi_final: Row | None) -> dict[str, Any]:
    """The metrics of a policy tested in row 0 and the last row only (the LLfTC combined test)."""
    s, a = m.final
    if any(v is None for v in s):
        return {}
    ratio = math.nan
    if pi_final is not None and None not in pi_final and sum(pi_final) > 0:
        ratio = float(np.mean(a) / np.mean(pi_final))
    return {"acc": float(np.mean(s)), "mean_actions": [float(v) for v in a], "action_ratio_vs_pi": ratio,
            "rows": "row 0 and the last row only"}


def policy_metrics(m: PolicyResults, protocol: str, epochs: int, n_tasks: int, pi_final: Row | None
                   ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """(the summary metrics, the per-pass series) of one policy.

    Summary: the sequential protocol and a one-pass run: rows 0..T; the cyclic protocol
    with every row of its last pass tested: that pass's matrices (``pass``: its 1-based
    number; ``first_pass``: the metrics of rows 0..T); a policy tested in row 0 and the
    last row only: ACC, mean actions and the action ratio of the last row. Series: the
    metrics of every fully tested pass (``cycle``: 1-based), cyclic only.
    """
    arr = lambda M: np.array(M, dtype=float)  # noqa: E731
    pi = None if pi_final is None else arr(pi_final)
    first = all_metrics(arr(m.success), arr(m.actions), pi) if _complete(m.success) and _complete(m.actions) else None
    passes = pass_matrices(m, n_tasks, epochs) if protocol == TaskProtocol.CYCLIC else {}
    series = []
    for e, (R, A) in passes.items():
        series.append({**all_metrics(arr(R), arr(A), pi), "cycle": e + 1})
    if protocol == TaskProtocol.CYCLIC and epochs > 1 and epochs - 1 in passes:
        R, A = passes[epochs - 1]
        summary = {**all_metrics(arr(R), arr(A), pi), "pass": epochs}
        if first is not None:
            summary["first_pass"] = first
        return summary, series
    if first is not None:
        return {**first, "pass": 1}, series
    return _final_only(m, pi_final), series


def curve(m: PolicyResults, rows: list[TestRow], n_tasks: int, protocol: str) -> list[dict[str, Any]]:
    """The continual-evaluation curve: every task's success at row 0 and at the end of each
    pass (cyclic: rows ``T``, ``c<e>.T``, ``final``) or after each task (sequential: rows
    ``k``), in test order; ``row``: the row's key."""
    out = []
    for r in rows:
        if protocol == TaskProtocol.CYCLIC and not (r.final or r.after in (0, n_tasks)):
            continue
        sr, _ = m.row(r) if not r.final else m.final
        if None not in sr:
            out.append({"row": r.key, "success": sr})
    return out


def libero_curves(m: PolicyResults, n_tasks: int, epochs: int) -> dict[str, Any]:
    """LIBERO's FWT, NBT and AUC (:mod:`llftc_bench.evaluation.libero`) of the cyclic
    protocol read as K stages (a task) of E checkpoints (a pass): ``c[tau, k, e]`` is the
    success on task k after pass e's training on task tau (row ``tau + 1`` of pass e). Needs
    a row after every task of every pass (``eval.every_cycle``); else ``undefined`` says why."""
    from llftc_bench.evaluation.libero import auc, libero_fwt, nbt

    c = np.full((n_tasks, n_tasks, epochs), np.nan)
    for e in range(epochs):
        for tau in range(n_tasks):
            r = TestRow(after=tau + 1) if e == 0 else TestRow(after=tau + 1, pass_=e)
            if not r.first_pass and r not in m.later:
                return {"undefined": "needs a test row after every task of every pass (eval.every_cycle: true)"}
            sr, _ = m.row(r)
            if None in sr:
                return {"undefined": f"row {r.key} was not tested on every task"}
            c[tau, :, e] = sr
    return {"fwt": libero_fwt(c), "nbt": nbt(c), "auc": auc(c), "checkpoints": "one per pass"}


def combined_vs_pi(episodes: list[EpisodeRecord], row: TestRow, n_tasks: int, max_actions: int,
                   policy: str = "llftc") -> dict[str, Any]:
    """The LLfTC combined test (Eq. 4) against pi alone on the same test seeds: the paired
    difference of success and of actions (failures at ``max_actions``) in ``row``, with
    its 90% interval over the test episodes (one seed: :func:`paired_difference`)."""
    from llftc_bench.evaluation.statistics import paired_difference

    def outcomes(p: str, r: TestRow) -> dict[tuple[int, int], EpisodeRecord]:
        return {(e.task, e.seed): e for e in episodes if e.phase == "test" and e.policy == p and e.row == r}

    a, b = outcomes(policy, row), outcomes("pi", TestRow.before_training())
    keys = sorted(set(a) & set(b))
    per_task = [[k for k in keys if k[0] == j] for j in range(n_tasks)]
    E = min((len(k) for k in per_task), default=0)
    if E == 0:
        return {}
    pick = [ks[:E] for ks in per_task]
    out: dict[str, Any] = {"row": row.key, "seeds": 1, "episodes": E}
    for what, val in (("success", lambda e: float(e.success)),
                      ("actions", lambda e: float(e.actions if e.success else max_actions))):
        A = np.array([[[val(a[k]) for k in ks] for ks in pick]])
        B = np.array([[[val(b[k]) for k in ks] for ks in pick]])
        iv = paired_difference(A, B, np.mean, n_resamples=2000)
        out[what] = {"difference": iv.value, "low": iv.low, "high": iv.high}
    return out


@dataclass(frozen=True)
class RunProgress:
    """What a run has done so far, as the results need it: the schedule and how far it got
    (``cursor`` steps), the episodes, what the run tests (``plan``), its protocol and epochs,
    the test budget a failure counts, the test episodes per cell, its wall time, the learning
    rule's summed statistics and the shared buffer's ``stats()``."""

    n_tasks: int
    schedule: list[Step]
    cursor: int
    episodes: list[EpisodeRecord]
    plan: TestPlan
    protocol: str
    epochs: int
    test_max_actions: int
    test_episodes: int
    wall_time: float
    method_stats: dict[str, float]
    buffer_stats: dict[str, list[int]]


def assemble(run: RunProgress, meta: RunMeta) -> RunResults:
    """The results of ``run``'s episodes so far; metrics only once its schedule is done.

    Metrics (:func:`policy_metrics`) are computed for every tested policy but pi when pi
    is not the main one; the action ratio compares with pi's final actions when pi was
    tested. The main policy also gets its continual-evaluation ``curve`` and LIBERO's
    metrics; the LLfTC combined test its paired difference against pi alone (``combined``).
    """
    n_tasks, plan = run.n_tasks, run.plan
    finished = run.cursor >= len(run.schedule)
    rows = tested_rows(run.schedule)
    tested = {s.policy for s in run.schedule if isinstance(s, TestStep)}  # eval.side_rows none: pi_theta only
    policies = {p: policy_results(run.episodes, p, n_tasks, rows, run.test_max_actions)
                for p in plan.policies if p in tested}
    metrics_by_policy: dict[str, dict[str, Any]] = {}
    series: dict[str, list[dict[str, Any]]] = {}
    extra: dict[str, Any] = {}
    if finished:
        pi_final = policies["pi"].final[1] if "pi" in policies else None
        for p, m in policies.items():
            if p == "pi" and plan.main != "pi":
                continue
            metrics_by_policy[p], cycles = policy_metrics(m, run.protocol, run.epochs, n_tasks, pi_final)
            if len(cycles) > 1:
                series[p] = cycles
        main_m = policies[plan.main]
        extra["curve"] = curve(main_m, rows, n_tasks, run.protocol)
        if run.protocol == TaskProtocol.CYCLIC and plan.learns:
            extra["libero"] = libero_curves(main_m, n_tasks, run.epochs)
        if "llftc" in policies and "pi" in policies:
            extra["combined"] = combined_vs_pi(run.episodes, rows[-1], n_tasks, run.test_max_actions)
    main = policies[plan.main]
    return RunResults(
        meta=meta, status="finished" if finished else "running", steps_done=run.cursor,
        steps_total=len(run.schedule), episodes=list(run.episodes),
        matrices={"success": main.success, "actions": main.actions}, policies=policies,
        metrics=metrics_by_policy.get(plan.main, {}), metrics_by_policy=metrics_by_policy,
        cycle_metrics=series, wall_time_s=round(run.wall_time, 2),
        peak_rss_mb=round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        method_stats=dict(run.method_stats), buffer_stats=run.buffer_stats, main=plan.main,
        test_episodes=run.test_episodes,
        curve=extra.get("curve", []), libero=extra.get("libero", {}), combined=extra.get("combined", {}))


__all__ = ["RunProgress", "assemble", "cell_sample", "combined_vs_pi", "curve", "libero_curves", "pass_matrices",
           "policy_metrics", "policy_results"]
