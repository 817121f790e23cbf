"""Learnability gates: does a suite's leaderboard say what a continual-learning benchmark must?

A suite can only rank methods if one network can learn its tasks, if forgetting happens
where it should, and if the references sit where they belong. The gates, measured on the
leaderboard rows of one suite (:func:`~llftc_bench.analysis.leaderboard_rows.aggregate`), each on
pi_theta alone and each with its interval (the rows' two-level bootstrap, 90%):

- ``single-task``: the ``single`` method's success on every task right after training on
  it (R[j, j], per task, over seeds and task orders) is at least ``min`` (default
  :data:`SINGLE_TASK_MIN`, 0.8) -- the plasticity ceiling: a task that one fresh network
  cannot learn cannot be forgotten.
- ``joint on top``: joint's ACC is not below any other learning method's: the paired
  difference joint - m has an interval that reaches 0 or above, for every m.
- ``finetune forgets``: finetune's sequential BWT is below 0 beyond its interval (the
  interval's high end < 0).
- ``GEM, ER beat finetune``: the paired ACC difference to finetune has its low end > 0,
  for gem and for er.
- for a suite with a memory budget, the gates of :mod:`llftc_bench.analysis.memory_gates`:
  ``memory binds`` (``max``), ``headroom`` (``min``), ``rehearsal told apart``, and
  ``b vs reservoir``, a measurement (:data:`REPORTED_ONLY`).

Which gates a suite's leaderboard carries, whether each is a gate or only reported, and
their thresholds are declared in the suite's preset, ``configs/suites/NAME.yaml``, section
``leaderboard:`` (read by :mod:`llftc_bench.reports.suites`, turned into a :class:`SuiteGates` by
:func:`declared`), with ``claims: true`` where the paper's claims are measured; a suite is
added without a change here. A gate whose rows are missing reads ``not measured`` (and
fails); ``pass``/``FAIL`` come from the numbers only. :func:`gate_lines` writes the section
that the leaderboard puts into a suite's README (``python -m llftc_bench.leaderboard --suite
NAME``), followed, where declared, by the paper's claims on every row (:func:`claim_lines`,
measured by :mod:`llftc_bench.evaluation.claims`).
"""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from llftc_bench.analysis import memory_gates
from llftc_bench.analysis.episode_stats import RESAMPLES, paired_to
from llftc_bench.evaluation.claims import CLAIMS, verdict
from llftc_bench.evaluation.statistics import Interval, two_level_bootstrap
from llftc_bench.protocol.schedule import TaskProtocol

#: the single-task gate's default threshold on R[j, j]
SINGLE_TASK_MIN = 0.8
#: methods that are references or baselines, not continual-learning methods
NOT_LEARNING = frozenset({"single", "joint", "pi_only", "random"})
#: every gate, in the order a leaderboard lists them, with its threshold's name and default (None: no threshold)
GATES: dict[str, tuple[str, float] | None] = {
    "single-task": ("min", SINGLE_TASK_MIN),
    "memory binds": ("max", memory_gates.BINDS_AT),
    "headroom": ("min", memory_gates.HEADROOM_MIN),
    "rehearsal told apart": None,
    "b vs reservoir": None,
    "joint on top": None,
    "finetune forgets": None,
    "GEM, ER beat finetune": None,
}
#: the gates of a suite with a memory budget (:mod:`llftc_bench.analysis.memory_gates`)
MEMORY_GATES = ("memory binds", "headroom", "rehearsal told apart", "b vs reservoir")
#: measurements that are reported whichever way they fall (outcome ``measured``, never pass or FAIL)
REPORTED_ONLY = frozenset({"b vs reservoir"})
#: a declared gate's kinds: a gate of the suite, or measured and reported only
KINDS = ("gate", "reported")


class GateDeclarationError(ValueError):
    """A suite's ``leaderboard:`` section that cannot be read; the message names the value and the fix."""


@dataclass(frozen=True)
class GateSpec:
    """One declared gate: ``gated`` (a gate of the suite) or reported; ``threshold`` (None: the gate has none)."""

    name: str
    gated: bool
    threshold: float | None = None


@dataclass(frozen=True)
class SuiteGates:
    """A suite's leaderboard declarations: its gates in :data:`GATES` order, whether the paper's claims are
    measured, and ``capacity``, the binding budget of the memory gates (the preset's shared
    ``buffer.capacity``; None where the buffer is per task)."""

    suite: str
    gates: tuple[GateSpec, ...]
    claims: bool = False
    capacity: int | None = None

    def spec(self, name: str) -> GateSpec | None:
        return next((g for g in self.gates if g.name == name), None)


def declared(suite: str, section: Any, capacity: int | None = None) -> SuiteGates:
    """A suite's :class:`SuiteGates` from its preset's ``leaderboard:`` mapping (``gates: {NAME: {kind: gate |
    reported, min/max: x}}``, ``claims: true|false``); :class:`GateDeclarationError` on anything else."""
    where = f"{suite if suite.endswith(('.yaml', '.yml')) else f'configs/suites/{suite}.yaml'}, leaderboard"
    section = {} if section is None else section
    if not isinstance(section, dict):
        raise GateDeclarationError(f"{where}: expected a mapping with keys gates, claims (and position), got "
                                   f"{type(section).__name__}")
    unknown = sorted(set(section) - {"gates", "claims", "position"})
    if unknown:
        raise GateDeclarationError(f"{where}: unknown key(s) {unknown}; expected gates, claims, position")
    gates = section.get("gates") or {}
    if not isinstance(gates, dict):
        raise GateDeclarationError(f"{where}.gates: expected a mapping of gate name -> {{kind: gate}}, e.g. "
                                   "'joint on top: {kind: gate}'")
    specs: dict[str, GateSpec] = {}
    for name, body in gates.items():
        if name not in GATES:
            raise GateDeclarationError(f"{where}.gates: unknown gate {name!r}; expected one of {list(GATES)}")
        body = body or {}
        threshold = GATES[name]
        allowed = {"kind"} | ({threshold[0]} if threshold else set())
        if not isinstance(body, dict) or set(body) - allowed or body.get("kind") not in KINDS:
            raise GateDeclarationError(
                f"{where}.gates[{name!r}] = {body!r}: expected a mapping with kind ({' or '.join(KINDS)})"
                + (f" and optionally {threshold[0]} (default {threshold[1]})" if threshold else ""))
        value = body.get(threshold[0], threshold[1]) if threshold else None
        if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise GateDeclarationError(f"{where}.gates[{name!r}].{threshold[0]} = {value!r}: expected a number")
        specs[name] = GateSpec(name, body["kind"] == "gate", None if value is None else float(value))
    if any(n in specs for n in MEMORY_GATES) and capacity is None:
        raise GateDeclarationError(f"{where}.gates: {[n for n in MEMORY_GATES if n in specs]} need a shared memory "
                                   "budget (buffer.per_task false in the preset)")
    claims = section.get("claims", False)
    if not isinstance(claims, bool):
        raise GateDeclarationError(f"{where}.claims = {claims!r}: expected true or false")
    return SuiteGates(suite, tuple(specs[n] for n in GATES if n in specs), claims, capacity)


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
    return {t: two_level_bootstrap(np.stack(v)[:, None, :], np.mean, n_resamples=RESAMPLES)
            for t, v in sorted(by_task.items())}


def evaluate(rows: Sequence, suite: SuiteGates) -> list[Gate]:
    """The gates ``suite`` declares, measured on its leaderboard ``rows`` (the module docstring), in
    :data:`GATES` order."""
    found: dict[str, Gate] = {}

    def add(name: str, passed: bool | None, detail: str) -> None:
        spec = suite.spec(name)
        if spec is not None:
            found[name] = Gate(name, passed, spec.gated, detail)

    def threshold(name: str) -> float:
        spec = suite.spec(name)
        default = GATES[name]
        return spec.threshold if spec is not None and spec.threshold is not None else default[1]

    single = _rows(rows, "single")
    if not single:
        add("single-task", None, "no `single` rows")
    else:
        parts, ok, low = [], True, threshold("single-task")
        for r in single:
            for task, iv in per_task_plasticity(r).items():
                ok &= iv.value >= low
                parts.append(f"{task} ({r.protocol}) {_iv(iv)}")
        add("single-task", ok, f"R[j, j] of single, >= {low} each: " + "; ".join(parts))

    if any(suite.spec(n) for n in MEMORY_GATES):
        memory_gates.evaluate(rows, suite.capacity, add, NOT_LEARNING, binds_at=threshold("memory binds"),
                              headroom_min=threshold("headroom"))
    parts, ok, seen = [], True, False
    for joint in _rows(rows, "joint"):
        for r in rows:
            if r.method in NOT_LEARNING or r.outcomes is None or r.pairing != joint.pairing:
                continue
            d = paired_to(joint.outcomes, joint.seed_keys, r.outcomes, r.seed_keys)["acc"]
            if d is None:
                continue
            seen = True
            ok &= d.high >= 0.0
            parts.append(f"joint - {r.method} ({r.protocol}) {_iv(d)}")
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
    return [found[n] for n in GATES if n in found]


def gate_lines(rows: Sequence, suite: SuiteGates) -> list[str]:
    """The leaderboard README's gate section of ``suite``: a Markdown table (and, where the suite declares
    ``claims``, the paper's claims after it: :func:`claim_lines`)."""
    lines = ["## Learnability gates", "",
             f"Suite `{suite.suite}`, measured on the rows above by `llftc_bench/analysis/gates.py` (pi_theta alone, 90% "
             "two-level intervals). `gate`: a gate of this suite; `reported`: measured, not a gate here.", "",
             "| gate | kind | outcome | measured |", "|---|---|---|---|"]
    for g in evaluate(rows, suite):
        outcome = ("not measured" if g.passed is None else "measured" if g.name in REPORTED_ONLY
                   else "pass" if g.passed else "FAIL")
        lines.append(f"| {g.name} | {'gate' if g.gated else 'reported'} | {outcome} | {g.detail} |")
    if suite.claims:
        lines += [""] + claim_lines(rows)
    return lines


#: the sentence of the "Claims" section on why its rows can be one number: Eq. 4 reads pi_theta only
#: through its proposal, so methods whose pi_theta proposes the same verb at every state the test
#: visits get the same LLfTC episodes (measured by ``benchmarks/llftc_trace.py``)
LLFTC_IDENTITY = (
    "Eq. 4 reads pi_theta only through its proposed action, so where every method's pi_theta proposes the same "
    "action at every state the test visits, the LLfTC episodes and these claims are the same for every method and "
    "measure pi with one fixed extra candidate, not what a method learned: on `paper_learns` (seed 0, default "
    "order) gem's, er's and joint's pi_theta propose MoveAhead at all 2768 decisions of the last row's LLfTC episodes, "
    "with logits that differ at every one, after training on the same buffer of 252 MoveAhead, 44 PickupObject "
    "and 4 rotation pairs (`python benchmarks/llftc_trace.py`).")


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
             "5: where it reaches it, the paper's count needs no training.", "", LLFTC_IDENTITY, "",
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


__all__ = ["GATES", "KINDS", "MEMORY_GATES", "NOT_LEARNING", "REPORTED_ONLY", "SINGLE_TASK_MIN", "Gate",
           "GateDeclarationError", "GateSpec", "SuiteGates", "claim_lines", "declared", "evaluate", "gate_lines",
           "per_task_plasticity"]
