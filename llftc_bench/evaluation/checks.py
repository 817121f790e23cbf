"""Input checks shared by the metric functions: arrays, shapes, rates, finiteness.

Each raises ``ValueError`` naming the value, what was expected, and the fix (see
:mod:`llftc_bench.evaluation.metrics` for the matrix conventions).
"""

from __future__ import annotations

import numpy as np


def _as_float_array(x, name: str) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(
            f"{name} could not be read as a numeric array ({err}); expected numbers, "
            f"e.g. a numpy array or a list of lists of floats. Fix: pass numeric values."
        ) from err
    return arr


def _first_bad(arr: np.ndarray, bad_mask: np.ndarray) -> tuple[str, float, int] | None:
    """(index text like ``2, 1``, the value there, how many are bad) of the first True of
    ``bad_mask``, or None."""
    if not bad_mask.any():  # the common case, without argwhere's index array (bootstraps check every resample)
        return None
    bad = np.argwhere(bad_mask)
    idx = tuple(int(v) for v in bad[0])
    return ", ".join(map(str, idx)), float(arr[idx]), len(bad)


def _check_finite(arr: np.ndarray, name: str, fix: str) -> None:
    first = _first_bad(arr, ~np.isfinite(arr))
    if first:
        where, value, count = first
        raise ValueError(
            f"{name}[{where}] = {value!r} ({count} non-finite "
            f"entr{'y' if count == 1 else 'ies'} in all); expected every entry measured and finite. "
            f"Fix: {fix}"
        )


def _check_matrix(M, name: str) -> np.ndarray:
    """Shape check shared by R and A: 2-D, (T+1, T), T >= 1, finite."""
    arr = _as_float_array(M, name)
    if arr.ndim != 2 or arr.shape[1] < 1 or arr.shape[0] != arr.shape[1] + 1:
        if arr.ndim == 2 and arr.shape[1] >= 1:
            expected = f"(T+1, T) = ({arr.shape[1] + 1}, {arr.shape[1]}) for T = {arr.shape[1]} tasks"
        else:
            expected = "(T+1, T) with T >= 1 tasks"
        raise ValueError(
            f"{name} has shape {arr.shape}; expected {expected}: row 0 is the evaluation before any "
            f"training, row i the evaluation after training through task i, one column per task. "
            f"Fix: include the pre-training row 0 and one row per trained task "
            f"(a square T x T matrix usually lacks row 0)."
        )
    _check_finite(
        arr,
        name,
        "evaluate every task after every training stage (and before training, row 0); "
        "an episode cut at max_actions is a failure, not a missing value.",
    )
    return arr


def _check_R(R, name: str = "R") -> np.ndarray:
    arr = _check_matrix(R, name)
    _check_rates(arr, name)
    return arr


def _check_rates(arr: np.ndarray, name: str) -> None:
    first = _first_bad(arr, (arr < 0.0) | (arr > 1.0))
    if first:
        where, value, _ = first
        raise ValueError(
            f"{name}[{where}] = {value!r} is outside [0, 1]; {name} holds success "
            f"rates (successful test episodes / test episodes). Fix: divide success counts by the "
            f"number of test episodes (percentages by 100)."
        )


def _check_A(A, name: str = "A") -> np.ndarray:
    arr = _check_matrix(A, name)
    _check_nonneg(arr, name)
    return arr


def _check_nonneg(arr: np.ndarray, name: str) -> None:
    first = _first_bad(arr, arr < 0.0)
    if first:
        where, value, _ = first
        raise ValueError(
            f"{name}[{where}] = {value!r} is negative; expected a mean action "
            f"count >= 0 (failures counted at max_actions). Fix: pass actions per episode, not a "
            f"difference or a normalised score."
        )


def _check_row(x, name: str) -> np.ndarray:
    arr = _as_float_array(x, name)
    if arr.ndim != 1 or arr.size < 1:
        raise ValueError(
            f"{name} has shape {arr.shape}; expected a 1-D row of T >= 1 per-task mean action counts. "
            f"Fix: pass the final row A[T] (e.g. A[-1]) of the action matrix."
        )
    _check_finite(arr, name, "evaluate every task; count a failed episode at max_actions.")
    _check_nonneg(arr, name)
    return arr
