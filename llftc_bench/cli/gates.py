"""Learnability gates: does a suite's leaderboard say what a continual-learning benchmark must?

A suite can only rank methods if one network can learn its tasks, if forgetting happens
where it should, and if the references sit where they belong. The gates, measured on the
leaderboard rows of one suite (:func:`~llftc_bench.cli.leaderboard.aggregate`), each on
pi_theta alone and each with its interval (the rows' two-level bootstrap, 90%):

- ``single-task``: the ``single`` method's success on every task right after training on
  it (R[j, j], per task, over seeds and task orders) is at least :data:`SINGLE_TASK_MIN`
  (0.8) -- the plasticity ceiling: a task that one fresh network cannot learn cannot be
  forgotten. A gate of ``rooms`` and ``goals``; reported, not gated, elsewhere.
- ``joint on top``: joint's ACC is not below any other learning method's: the paired
  difference joint - m has an interval that reaches 0 or above, for every m.
- ``finetune forgets``: finetune's sequential BWT is below 0 beyond its interval (the
  interval's high end < 0). A gate of ``goals``, where forgetting must live.
- ``GEM, ER beat finetune``: the paired ACC difference to finetune has its low end > 0,
  for gem and for er.
- a suite with a memory budget (:data:`BUDGET_SUITES`) has, instead of ``joint on top``, the
  gates of :mod:`llftc_bench.cli.memory_gates`: ``memory binds``, ``headroom``, ``rehearsal
  told apart``, and ``b vs reservoir`` reported.

A gate whose rows are missing reads ``not measured`` (and fails); ``pass``/``FAIL`` come
from the numbers only. :func:`gate_lines` writes the section that the leaderboard puts into
a suite's README (``python -m llftc_bench.leaderboard --suite NAME``), followed, for the
``paper`` suite, by the paper's claims on every row (:func:`claim_lines`, measured by
:mod:`llftc_bench.evaluation.claims`).
"""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from llftc_bench.cli import memory_gates
from llftc_bench.cli.episode_stats import RESAMPLES, paired_to
from llftc_bench.evaluation.claims import CLAIMS, verdict
from llftc_bench.evaluation.statistics import Interval, two_level_bootstrap
from llftc_bench.protocol.schedule import TaskProtocol

#: the single-task gate's threshold on R[j, j]
SINGLE_TASK_MIN = 0.8
#: methods that are references or baselines, not continual-learning methods
NOT_LEARNING = frozenset({"single", "joint", "pi_only", "random"})
#: the suites (``configs/suites/<name>.yaml``) whose leaderboards carry gates
SUITES = ("paper", "rooms", "goals", "long", "budget")
#: suites where each gate is a gate (elsewhere it is reported only)
GATED: dict[str, frozenset[str]] = {
    "single-task": frozenset({"rooms", "goals"}),
    "joint on top": frozenset({"paper", "rooms", "goals", "long"}),
    "finetune forgets": frozenset({"goals"}),
    "GEM, ER beat finetune": frozenset(SUITES),
    "memory binds": frozenset({"budget"}),
    "headroom": frozenset({"budget"}),
    "rehearsal told apart": frozenset({"budget"}),
    "b vs reservoir": frozenset(),
}
#: suites with a memory budget: their gates of :mod:`llftc_bench.cli.memory_gates` replace ``joint on top``
#: (joint keeps its own unbounded buffer there, so it shares no config with the bounded rows)
BUDGET_SUITES = frozenset({"budget"})
#: measurements that are reported whichever way they fall (outcome ``measured``, never pass or FAIL)
REPORTED_ONLY = frozenset({"b vs reservoir"})


@dataclass(frozen=True)
class Gate:
    """One gate's outcome: ``passed`` is None when its rows were not there."""

    name: str
    passed: bool | None
    gated: bool  # a gate of this suite, or only reported
    detail: str


def _iv(iv: Interval) -> str:
    return f"{iv.value:.2f} [{iv.low:.2f}, {iv.high:.2f}]"


def _rows(rows: Sequence, method: str, protocol: str | None = None) -> list:
    return [r for r in rows if r.method == method and r.outcomes is not None
            and (protocol is None or r.protocol == protocol)]


def per_task_plasticity(row) -> dict[str, Interval]:
    """R[j, j] of ``row`` per task name (a row may hold several task orders: position j of
    each run's order is mapped back to its task), each a two-level interval over the runs
    that hold the task (seeds x orders) and their test episodes."""
    by_task: dict[str, list[np.ndarray]] = {}
    for k, key in enumerate(row.seed_keys):
        order = json.loads(key.split("/", 1)[1])
        for j, task in enumerate(order):
            by_task.setdefault(str(task), []).append(row.outcomes[k, j + 1, j, :])
    return {t: two_level_bootstrap(np.stack(v)[:, None, :], lambda m: float(m.mean()), n_resamples=RESAMPLES)
            for t, v in sorted(by_task.items())}


def evaluate(rows: Sequence, suite: str) -> list[Gate]:
    """The gates of ``suite`` on its leaderboard ``rows`` (see the module docstring)."""
    out: list[Gate] = []

    def add(name: str, passed: bool | None, detail: str) -> None:
        out.append(Gate(name, passed, suite in GATED[name], detail))

    single = _rows(rows, "single")
    if not single:
        add("single-task", None, "no `single` rows")
    else:
        parts, ok = [], True
        for r in single:
            for task, iv in per_task_plasticity(r).items():
                ok &= iv.value >= SINGLE_TASK_MIN
                parts.append(f"{task} ({r.protocol}) {_iv(iv)}")
        add("single-task", ok, f"R[j, j] of single, >= {SINGLE_TASK_MIN} each: " + "; ".join(parts))

    if suite in BUDGET_SUITES:
        from llftc_bench.config.presets import load_preset, suite_preset

        memory_gates.evaluate(rows, load_preset(suite_preset(suite)).buffer.capacity, add, NOT_LEARNING)
    parts, ok, seen = [], True, False
    for joint in _rows(rows, "joint") if suite not in BUDGET_SUITES else []:
        for r in rows:
            if r.method in NOT_LEARNING or r.outcomes is None or r.pairing != joint.pairing:
                continue
            d = paired_to(joint.outcomes, joint.seed_keys, r.outcomes, r.seed_keys)["acc"]
            if d is None:
                continue
            seen = True
            ok &= d.high >= 0.0
            parts.append(f"joint - {r.method} ({r.protocol}) {_iv(d)}")
    if suite not in BUDGET_SUITES:
        add("joint on top", ok if seen else None,
            "paired ACC difference, high end >= 0 each: " + "; ".join(parts) if seen
            else "no joint rows paired with a learning method")

    ft = _rows(rows, "finetune", TaskProtocol.SEQUENTIAL)
    bwt = [r.theta.get("bwt") for r in ft if r.theta.get("bwt") is not None]
    add("finetune forgets", bwt[0].high < 0.0 if bwt else None,
        f"finetune sequential BWT {_iv(bwt[0])}, high end < 0" if bwt else "no sequential finetune row with a BWT")

    parts, ok, missing = [], True, []
    for method in ("gem", "er"):
        diffs = [(r, r.vs_finetune.get("acc")) for r in _rows(rows, method) if r.vs_finetune.get("acc") is not None]
        if not diffs:
            missing.append(method)
        for r, d in diffs:
            ok &= d.low > 0.0
            parts.append(f"{method} - finetune ({r.protocol}) {_iv(d)}")
    detail = "paired ACC difference, low end > 0 each: " + "; ".join(parts)
    if missing:
        detail += f"{'; ' if parts else ''}no {'/'.join(missing)} row paired with finetune"
    add("GEM, ER beat finetune", None if missing else ok, detail)
    return out


def gate_lines(rows: Sequence, suite: str) -> list[str]:
    """The leaderboard README's gate section for ``suite``: a Markdown table (and, for the
    suites of :data:`CLAIM_SUITES`, the paper's claims after it: :func:`claim_lines`)."""
    lines = ["## Learnability gates", "",
             f"Suite `{suite}`, measured on the rows above by `llftc_bench/cli/gates.py` (pi_theta alone, 90% "
             "two-level intervals). `gate`: a gate of this suite; `reported`: measured, not a gate here.", "",
             "| gate | kind | outcome | measured |", "|---|---|---|---|"]
    for g in evaluate(rows, suite):
        outcome = ("not measured" if g.passed is None else "measured" if g.name in REPORTED_ONLY
                   else "pass" if g.passed else "FAIL")
        lines.append(f"| {g.name} | {'gate' if g.gated else 'reported'} | {outcome} | {g.detail} |")
    if suite in CLAIM_SUITES:
        lines += [""] + claim_lines(rows)
    return lines


#: the suites whose leaderboards carry the paper's claims
CLAIM_SUITES = frozenset({"paper"})


def claim_lines(rows: Sequence) -> list[str]:
    """The README's "Claims" section: every claim of :data:`llftc_bench.evaluation.claims.CLAIMS`
    on every row that tested LLfTC and pi alone (``Row.claims``), with its verdict."""
    lines = ["## Claims", "",
             "The paper's Table 2 claims on every row that tested LLfTC (the Eq. 4 combined test, `llftc`) and pi "
             "alone, measured by `llftc_bench/evaluation/claims.py`: per run, LLfTC in its last row (after all "
             "training) and in row 0 (before training), pi alone in row 0, paired by task and test seed; a task "
             "is completed when its success over the cell's test episodes is >= 0.5; executed actions = actions - "
             "failed_actions (the paper discards a refused action); the ratios are a run's sum of LLfTC's actions "
             "over pi alone's, on the (task, test seed) pairs where both complete (the paper's 0.43: its three "
             "completed scenes) and on all pairs with a failure at the budget (the paper's 0.785: all five). "
             "Mean over runs [90% paired two-level interval: runs, then test episodes within runs, resampled "
             "with the same indices for every policy, 2000 resamples]. A count of tasks at the 0.5 threshold is "
             "not smooth: resampling the episodes of a cell near 0.5 moves it across, so a count's interval can "
             "lie beside its mean. `reproduced`: the interval clears the paper's value on the claim's side (at "
             "least it for the counts and the difference, below it for the ratios); `not reproduced`: it lies "
             "wholly on the other side; `not told apart`: it holds the paper's value. The paper's 3 of 5 for pi "
             "alone is its RRT column (under the budget in scenes 1, 3, 4); row 0 is held against LLfTC's 3 of "
             "5: where it reaches it, the paper's count needs no training.", "",
             "| row | claim | paper | runs | measured | verdict |", "|---|---|---|---|---|---|"]
    found = [r for r in rows if r.claims]
    if not found:
        return lines + [f"| - | {c.claim} | {c.paper} | 0 | not measured | not measured |" for c in CLAIMS]
    for r in found:
        for c in CLAIMS:
            iv = r.claims.get(c.key)
            measured = "n/a" if iv is None else f"{iv.value:.2f} [{iv.low:.2f}, {iv.high:.2f}]"
            lines.append(f"| {r.method} ({r.protocol}) | {c.claim} | {c.paper} | {iv.seeds if iv else 0} | "
                         f"{measured} | {verdict(iv, c)} |")
    return lines


__all__ = ["CLAIM_SUITES", "GATED", "SUITES", "Gate", "NOT_LEARNING", "SINGLE_TASK_MIN", "claim_lines", "evaluate",
           "gate_lines", "per_task_plasticity"]
