"""The paper's Table 2 of one run: tasks completed by LLfTC and its action ratio to pi alone."""
from __future__ import annotations

from llftc_bench.protocol.results import RunResults
from llftc_bench.protocol.schedule import TestRow

#: Table 2's "completed": a task whose final-row success (over its test episodes) is at least this
COMPLETED_MIN = 0.5


def is_completed(v) -> bool:
    """Whether a task's final-row success counts as completed in Table 2 (>= :data:`COMPLETED_MIN`)."""
    return v is not None and v >= COMPLETED_MIN


def completed(success) -> int:
    """Table 2's count: the tasks of a final row that :func:`is_completed`."""
    return sum(1 for v in success if is_completed(v))


def table2(results: RunResults) -> dict[str, float]:
    """The paper's two test claims of one run, from LLfTC's final row (after all training):
    ``completed``, the tasks with success >= :data:`COMPLETED_MIN` (paper: 3 of 5), and
    ``action_ratio``, LLfTC's mean actions over the tasks / pi alone's on the same tasks
    (paper: below 1/2; failures count at the budget). nan when the run did not test LLfTC
    (and the ratio also when it did not test pi, or pi's mean is 0)."""
    final = {p: r.later.get(TestRow.after_all_training()) for p, r in results.policies.items()}
    nan = float("nan")
    if final.get("llftc") is None:
        return {"completed": nan, "action_ratio": nan}
    s, a = final["llftc"]
    ratio = nan
    if final.get("pi") is not None:
        pa = final["pi"][1]
        if all(v is not None for v in (*a, *pa)) and sum(pa) > 0:
            ratio = float(sum(a) / sum(pa))
    return {"completed": float(completed(s)), "action_ratio": ratio}
