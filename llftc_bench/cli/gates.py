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
a suite's README (``python -m llftc_bench.leaderboard --suite NAME``).
"""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from llftc_bench.cli import memory_gates
from llftc_bench.cli.episode_stats import RESAMPLES, paired_to
from llftc_bench.evaluation.statistics import Interval, two_level_bootstrap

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

        memory_gates.evaluate(rows, load_preset(suite_preset(suite)).buffer.capacity, add)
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

    ft = _rows(rows, "finetune", "sequential")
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
    """The leaderboard README's gate section for ``suite``: a Markdown table (and, for
    ``paper``, the paper's claims: :func:`claim_lines`)."""
    lines = ["## Learnability gates", "",
             f"Suite `{suite}`, measured on the rows above by `llftc_bench/cli/gates.py` (pi_theta alone, 90% "
             "two-level intervals). `gate`: a gate of this suite; `reported`: measured, not a gate here.", "",
             "| gate | kind | outcome | measured |", "|---|---|---|---|"]
    for g in evaluate(rows, suite):
        outcome = ("not measured" if g.passed is None else "measured" if g.name in REPORTED_ONLY
                   else "pass" if g.passed else "FAIL")
        lines.append(f"| {g.name} | {'gate' if g.gated else 'reported'} | {outcome} | {g.detail} |")
    if suite == "paper":
        lines += [""] + claim_lines(rows)
    return lines


#: the paper's Table 2 claims: (row stat key, claim, the paper's words, its value, True: at least it, False: below it)
CLAIMS = (
    ("llftc_completed", "tasks completed at test", "3 of 5", 3.0, True),
    ("llftc_action_ratio", "LLfTC's actions / pi alone's", "below 0.5 (more than 2x fewer)", 0.5, False),
)


def claim_verdict(low: float, high: float, value: float, at_least: bool) -> str:
    """``reproduced`` when the interval [low, high] clears the paper's ``value`` on the
    claimed side (``at_least``: low >= value; else: high < value), ``not reproduced`` when
    it lies wholly on the other side, ``not told apart`` when it holds the value."""
    if (low >= value) if at_least else (high < value):
        return "reproduced"
    if (high < value) if at_least else (low >= value):
        return "not reproduced"
    return "not told apart"


def claim_lines(rows: Sequence, method: str = "gem") -> list[str]:
    """The paper's two test claims re-measured on the ``method`` rows (LLfTC is GEM on
    pi's successes): each the mean over runs [90% bootstrap over runs] of the per-run value
    of :func:`llftc_bench.cli.report.table2` (LLfTC's final row)."""
    lines = ["## The paper's claims", "",
             f"LLfTC (`{method}` rows), after all training, per run: the tasks whose LLfTC success is >= 0.5, "
             "and LLfTC's mean actions over pi alone's on the same test seeds; mean over runs [90% bootstrap "
             "over runs]. `reproduced`: the interval clears the paper's value on its side; `not reproduced`: "
             "it lies wholly on the other side; `not told apart`: it holds the paper's value.", "",
             "| claim | paper | protocol | runs | measured | outcome |", "|---|---|---|---|---|---|"]
    found = [r for r in rows if r.method == method and r.stats.get("llftc_completed") is not None
             and r.stats["llftc_completed"].n_defined]
    if not found:
        return lines + [f"| {c} | {paper} | - | 0 | not measured | not measured |" for _, c, paper, _, _ in CLAIMS]
    for r in found:
        for key, claim, paper, value, at_least in CLAIMS:
            st = r.stats[key]
            if not st.n_defined:
                lines.append(f"| {claim} | {paper} | {r.protocol} | 0 | n/a | not measured |")
                continue
            lines.append(f"| {claim} | {paper} | {r.protocol} | {st.n_defined} | {st.format(2)} | "
                         f"{claim_verdict(st.low, st.high, value, at_least)} |")
    return lines


__all__ = ["CLAIMS", "GATED", "SUITES", "Gate", "NOT_LEARNING", "SINGLE_TASK_MIN", "claim_lines", "claim_verdict",
           "evaluate", "gate_lines", "per_task_plasticity"]
