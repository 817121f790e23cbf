"""Leaderboard rows identical to another row: two methods that did the same thing.

Two rows of one pairing (same protocol, commit and config but the method,
:attr:`~llftc_bench.analysis.leaderboard_rows.Row.pairing`) are identical when they hold the same
runs (seeds and task orders) and every run's episodes are equal: each episode's task,
scene, phase, policy, row, seed, success, action counts, choices, reason and buffer size,
all but its wall time, and its training loss to float32 rounding (relative :data:`LOSS_RTOL`:
a loss summed in another order differs in its last bit; :func:`fingerprint`,
:func:`same_runs`). Such rows are one method under two names on that config, and their equal numbers are no evidence that the methods are equal
in general. The leaderboard says so (:func:`identical_lines`, ``results.csv``
``identical_to``), with the cause where the result files tell it (:func:`cause`): a
projecting method (GEM, A-GEM) whose ``method_stats.projections`` is 0 in every run never
changed a gradient, so it trained as finetune does.
"""
from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence

#: episode keys that differ between two runs of one computation
UNSTABLE_KEYS = ("wall_time",)
#: two training losses are equal when they differ by at most this, relative (float32's
#: resolution is 1.2e-7: a few units of its last bit)
LOSS_RTOL = 1e-6

Fingerprint = tuple[str, tuple[float, ...]]


def fingerprint(res) -> Fingerprint:
    """``res``' episodes (a :class:`~llftc_bench.protocol.results.RunResults`) as a digest of
    every key but :data:`UNSTABLE_KEYS` and ``loss``, and the losses apart (NaN: no loss)."""
    rows = [{k: v for k, v in e.to_json().items() if k not in UNSTABLE_KEYS and k != "loss"} for e in res.episodes]
    digest = hashlib.sha256(json.dumps(rows, sort_keys=True, default=str).encode()).hexdigest()
    losses = tuple(math.nan if e.loss is None else float(e.loss) for e in res.episodes if e.phase == "train")
    return digest, losses


def same_runs(a: Sequence[Fingerprint], b: Sequence[Fingerprint]) -> bool:
    """Whether two rows' runs (fingerprints in one seed-key order) are identical: equal
    digests and losses equal to :data:`LOSS_RTOL` (NaN equals NaN)."""
    def close(x: float, y: float) -> bool:
        return (math.isnan(x) and math.isnan(y)) or abs(x - y) <= LOSS_RTOL * max(abs(x), abs(y))

    return bool(a) and len(a) == len(b) and all(
        da == db and len(la) == len(lb) and all(close(x, y) for x, y in zip(la, lb, strict=True))
        for (da, la), (db, lb) in zip(a, b, strict=True))


def summed_stats(members: Sequence) -> dict[str, float]:
    """``method_stats`` summed over a row's runs, the keys every run has."""
    keys = set.intersection(*(set(r.method_stats) for r in members)) if members else set()
    return {k: float(sum(float(r.method_stats[k]) for r in members)) for k in sorted(keys)}


def cause(row) -> str:
    """Why ``row`` equals another row, where its ``method_stats`` tell: "" otherwise."""
    if row.method_stats.get("projections", None) == 0.0:
        return (f"no projection happened (`method_stats.projections` is 0 in each of its {len(row.runs)} runs: "
                "no gradient was changed)")
    return ""


def mark(rows: Sequence) -> None:
    """Set ``identical_to`` of every row: the other methods of its pairing whose rows hold
    the same runs with equal :func:`fingerprint` s (the baseline, finetune, first)."""
    for r in rows:
        same = [o for o in rows if o is not r and o.pairing == r.pairing and o.seed_keys == r.seed_keys
                and same_runs(r.fingerprints, o.fingerprints)]
        r.identical_to = sorted((o.method for o in same), key=lambda m: (m != "finetune", m))


def note(row) -> str:
    """The README's words for an identical row, e.g. ``identical to finetune: no projection
    happened (...); also to agem``; "" when it equals no other row."""
    if not row.identical_to:
        return ""
    first, *rest = row.identical_to
    why = cause(row)
    return (f"identical to {first}" + (f": {why}" if why else "")
            + (f"; also to {', '.join(rest)}" if rest else ""))


def identical_lines(rows: Sequence) -> list[str]:
    """The README's section on identical rows (a sentence when there is none)."""
    rtol = f"{LOSS_RTOL:.0e}".replace("e-0", "e-")
    lines = ["## Rows identical to another row", "",
             "Rows of one protocol, commit and config (but the method) whose runs have the same seeds and task "
             "orders and equal episodes in every run (success, actions, choices, buffer size: all but wall time; "
             f"training losses to float32 rounding, relative {rtol}; `llftc_bench/analysis/identical.py`): one "
             "computation under two names, so their equal numbers say nothing about the methods in general.", ""]
    marked = [r for r in rows if r.identical_to]
    if not marked:
        return lines + ["None."]
    return lines + [f"- {r.method} ({r.protocol}, {r.config_hash}): {note(r)}" for r in marked]


__all__ = ["LOSS_RTOL", "UNSTABLE_KEYS", "Fingerprint", "cause", "fingerprint", "identical_lines", "mark", "note",
           "same_runs", "summed_stats"]
