"""The gates of a suite with a memory budget (``budget``): does the memory bind, and does it rank?

A suite whose memory keeps every pair cannot rank the rehearsal methods: ER then replays
what joint trains on and GEM constrains on every past pair. Measured on the leaderboard rows
(:mod:`llftc_bench.analysis.leaderboard_rows`), on pi_theta alone, 90% paired two-level intervals;
"bounded" rows are those whose buffer is shared (``buffer.per_task`` false) at the suite's
own budget (its preset's ``buffer.capacity``, the binding budget):

- ``memory binds``: in every run of every bounded row, each task but the last keeps at most
  :data:`BINDS_AT` (half) of the pairs it offered (``buffer_stats``: kept / offered); the
  last task was just trained, its pairs are the newest.
- ``headroom``: joint (every pair of every task, its unbounded buffer) minus the best bounded learning method
  (highest pi_theta ACC; references and baselines left out): mean >= :data:`HEADROOM_MIN`
  and the interval's low end > 0, so a better use of memory has room to show.
- ``rehearsal told apart``: at least one of gem - er, gem - agem, er - agem (the paper's
  selection rule ``b``, bounded) has an interval that excludes 0.
- ``b vs reservoir`` (reported, never a gate): er and gem under the paper's B ranking
  minus the same method under reservoir sampling, whichever way it falls.

Rows of different buffers have different config hashes, so they are paired here by seed
and task order (the test seeds are the same), not by the leaderboard's pairing key.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from llftc_bench.analysis.episode_stats import paired_to
from llftc_bench.evaluation.statistics import Interval

#: ``memory binds``: the largest kept / offered of a past task
BINDS_AT = 0.5
#: ``headroom``: the smallest mean of joint - the best bounded method
HEADROOM_MIN = 0.05
#: the rehearsal methods whose pairwise differences must separate at least once
REHEARSAL = ("gem", "er", "agem")


def _iv(iv: Interval) -> str:
    return f"{iv.value:+.2f} [{iv.low:+.2f}, {iv.high:+.2f}]"


def _acc(row) -> float:
    return row.acc if math.isfinite(row.acc) else -math.inf


def bounded(rows: Sequence, capacity: int) -> list:
    """The rows with a shared buffer of ``capacity`` entries and per-episode records."""
    return [r for r in rows if r.outcomes is not None and not r.memory.per_task and r.memory.capacity == capacity]


def difference(a, b) -> Interval | None:
    """Row ``a`` minus row ``b`` on pi_theta ACC, paired by seed, task order and test episode."""
    return paired_to(a.outcomes, a.seed_keys, b.outcomes, b.seed_keys)["acc"]


def evaluate(rows: Sequence, capacity: int, add: Callable[[str, bool | None, str], None],
             references: frozenset[str], binds_at: float = BINDS_AT, headroom_min: float = HEADROOM_MIN) -> None:
    """Add the gates of the module docstring for the binding budget ``capacity`` (``add(name, passed, detail)``);
    ``references``: the methods that are references or baselines, never "the best bounded method";
    ``binds_at``, ``headroom_min``: the thresholds of ``memory binds`` and ``headroom``."""
    at = bounded(rows, capacity)

    worst, missing = [], []
    for r in sorted(at, key=lambda r: (r.method, r.memory.selection)):
        if not r.kept_offered:
            missing.append(r.method)
            continue
        past = [v for run in r.kept_offered for v in run[:-1] if math.isfinite(v)]
        if past:
            worst.append((max(past), f"{r.method} ({r.memory.label})"))
    if not worst:
        add("memory binds", None, f"no bounded row at {capacity} entries with buffer_stats")
    else:
        top = max(v for v, _ in worst)
        detail = (f"largest kept/offered of a task but the last, <= {binds_at} in every run: "
                  + "; ".join(f"{name} {v:.2f}" for v, name in worst))
        if missing:
            detail += f"; no buffer_stats: {', '.join(missing)}"
        add("memory binds", top <= binds_at and not missing, detail)

    learners = [r for r in at if r.method not in references]
    joints = [r for r in rows if r.method == "joint" and r.outcomes is not None]
    if not learners or not joints:
        add("headroom", None, "no joint row" if not joints else f"no bounded learning row at {capacity} entries")
    else:
        best = max(learners, key=_acc)
        d = difference(joints[0], best)
        if d is None:
            add("headroom", None, f"joint and {best.method} share no seed")
        else:
            add("headroom", d.value >= headroom_min and d.low > 0.0,
                f"joint ({joints[0].memory.label}) - best bounded, {best.method} ({best.memory.label}, ACC "
                f"{best.acc:.2f}): {_iv(d)}; mean >= {headroom_min} and low end > 0")

    paper_rule = {r.method: r for r in at if r.memory.selection == "b"}
    parts, apart = [], False
    for i, m in enumerate(REHEARSAL):
        for n in REHEARSAL[i + 1:]:
            if m in paper_rule and n in paper_rule and (d := difference(paper_rule[m], paper_rule[n])) is not None:
                apart |= d.distinguishable
                parts.append(f"{m} - {n} {_iv(d)}{'' if d.distinguishable else ' ≈'}")
    add("rehearsal told apart", apart if parts else None,
        ("paired ACC difference at selection b, one interval excludes 0: " + "; ".join(parts)) if parts
        else f"fewer than two of {list(REHEARSAL)} at {capacity} entries, selection b")

    parts = []
    for m in ("er", "gem"):
        by = {r.memory.selection: r for r in at if r.method == m}
        if "b" in by and "reservoir" in by and (d := difference(by["b"], by["reservoir"])) is not None:
            parts.append(f"{m}: b - reservoir {_iv(d)}{'' if d.distinguishable else ' ≈'}")
    add("b vs reservoir", None if not parts else True,
        "paired ACC difference: " + "; ".join(parts) if parts else "no er or gem row under both b and reservoir")


__all__ = ["BINDS_AT", "HEADROOM_MIN", "REHEARSAL", "bounded", "difference", "evaluate"]
