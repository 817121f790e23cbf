"""Continual-learning metrics: pure functions on success and action matrices.

Conventions (shared by every function here):

- ``R`` is the ``(T+1, T)`` success matrix. ``R[0, j]`` is the success rate on task
  ``j`` before any training, ``R[i, j]`` (``i >= 1``) the success rate on task ``j``
  after training through task ``i``. Tasks are 1-based in the formulas (row ``i`` is
  the row after task ``i``), columns are 0-based numpy indices: task ``j`` is column
  ``j - 1``. Entries are rates in ``[0, 1]``.
- ``A`` is the same-shape action matrix: the mean number of actions per test episode
  on task ``j`` after training through task ``i``, failures counted at ``max_actions``
  (paper: 200). Lower is better. Entries are finite and ``>= 0``.
- Undefined is ``nan``, never a crash: with one task (``T == 1``) there is no earlier
  task to forget or transfer to, so BWT, FWT, forgetting and action forgetting are
  ``float("nan")``. A result writer that needs strict JSON must map ``nan`` to ``null``.
- Bad input (wrong shape, NaN, a rate outside ``[0, 1]``) raises ``ValueError`` naming
  the value, what was expected, and the fix.

References: GEM (Lopez-Paz and Ranzato 2017) for ACC/BWT/FWT; Chaudhry et al. 2018
(RWalk) for forgetting. LIBERO's per-epoch metrics are in :mod:`~llftc_bench.evaluation.libero`,
confidence intervals in :mod:`~llftc_bench.evaluation.statistics`, the input checks in
:mod:`~llftc_bench.evaluation.checks`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from llftc_bench.evaluation.checks import _as_float_array, _check_A, _check_R, _check_row

__all__ = [
    "acc",
    "bwt",
    "plasticity",
    "just_trained",
    "fwt",
    "forgetting",
    "mean_actions",
    "action_forgetting",
    "action_ratio",
    "cycle_metrics",
    "all_metrics",
]

METRIC_KEYS = (
    "acc",
    "bwt",
    "plasticity",
    "fwt",
    "forgetting",
    "mean_actions",
    "action_forgetting",
    "action_ratio_vs_pi",
    "task_just_trained",
    "task_final",
)
"""The keys of :func:`all_metrics`, fixed: result files and leaderboards use them."""



# --------------------------------------------------------------------------- GEM metrics


def acc(R) -> float:
    """Average accuracy (GEM paper): ``ACC = 1/T sum_{j=1}^{T} R[T, j]``.

    The mean success rate over all tasks after training through the last task.
    Defined for every ``T >= 1``.
    """
    R = _check_R(R)
    return float(R[-1].mean())


def bwt(R) -> float:
    """Backward transfer (GEM paper): ``BWT = 1/(T-1) sum_{j=1}^{T-1} (R[T, j] - R[j, j])``.

    Negative = forgetting. Divided by ``T - 1`` as in the paper's text; the GEM
    reference code divides by ``T`` instead (its numbers are ``(T-1)/T`` of these).
    ``T == 1``: no earlier task, returns ``nan``.
    """
    R = _check_R(R)
    T = R.shape[1]
    if T == 1:
        return math.nan
    j = np.arange(T - 1)  # 0-based columns of tasks 1..T-1; task j+1 is learned at row j+1
    return float((R[T, j] - R[j + 1, j]).sum() / (T - 1))


def plasticity(R) -> float:
    """Plasticity: ``1/T sum_{j=1}^{T} R[j, j]``, the success on each task right after
    training on it (the diagonal that :func:`bwt` subtracts). Next to BWT it tells a
    method that forgets what it learned (high plasticity, negative BWT) from one that
    never learned (low plasticity, BWT near 0). Defined for every ``T >= 1``.
    """
    R = _check_R(R)
    T = R.shape[1]
    return float(R[np.arange(1, T + 1), np.arange(T)].mean())


def just_trained(R) -> np.ndarray:
    """``R[j, j]`` per task ``j`` (1-based rows, as :func:`plasticity` averages them): the success on
    each task right after its own training. Beside the final row ``R[T, :]`` it shows where a
    positive BWT comes from: a task learned late (low ``R[j, j]``, high ``R[T, j]``: it kept
    improving while later tasks trained) rather than a task remembered better
    (docs/protocol-and-metrics.md)."""
    R = _check_R(R)
    T = R.shape[1]
    return R[np.arange(1, T + 1), np.arange(T)].copy()


def fwt(R) -> float:
    """Forward transfer (GEM paper): ``FWT = 1/(T-1) sum_{j=2}^{T} (R[j-1, j] - R[0, j])``.

    Success on task ``j`` just before training on it, minus its pre-training baseline
    ``b_j = R[0, j]`` (the paper's random initialisation). Divided by ``T - 1`` as in
    the paper's text; the GEM reference code divides by ``T``. ``T == 1``: returns ``nan``.
    """
    R = _check_R(R)
    T = R.shape[1]
    if T == 1:
        return math.nan
    c = np.arange(1, T)  # 0-based columns of tasks 2..T; the row before task c+1 is row c
    return float((R[c, c] - R[0, c]).sum() / (T - 1))


def forgetting(R) -> float:
    """Average forgetting (Chaudhry et al. 2018): mean over ``j < T`` of
    ``f_j = max_{i in 1..T-1} R[i, j] - R[T, j]``.

    The max runs over every row after some training (row 0 excluded), including rows
    before task ``j`` was trained. Not clipped: a task that ends better than it ever
    was has negative ``f_j``. Avalanche's variant uses ``R[j, j]`` in place of the max;
    its mean equals ``-bwt(R)``, so it is not a separate function here.
    ``T == 1``: no task before the last, returns ``nan``.
    """
    R = _check_R(R)
    T = R.shape[1]
    if T == 1:
        return math.nan
    best = R[1:T, : T - 1].max(axis=0)
    return float((best - R[T, : T - 1]).mean())


# Batched forms: the same formulas on ``(..., T+1, T)`` stacks (every resample and run of a
# bootstrap at once, :func:`llftc_bench.evaluation.statistics.batched`), without the checks
# (the bootstraps pass cell means of checked 0/1 outcomes). tests/test_metrics.py holds each
# equal to its scalar form.


def _acc_batched(R: np.ndarray) -> np.ndarray:
    return R[..., -1, :].mean(axis=-1)


def _bwt_batched(R: np.ndarray) -> np.ndarray:
    T = R.shape[-1]
    if T == 1:
        return np.full(R.shape[:-2], math.nan)
    j = np.arange(T - 1)
    return (R[..., T, j] - R[..., j + 1, j]).sum(axis=-1) / (T - 1)


def _plasticity_batched(R: np.ndarray) -> np.ndarray:
    T = R.shape[-1]
    return R[..., np.arange(1, T + 1), np.arange(T)].mean(axis=-1)


def _fwt_batched(R: np.ndarray) -> np.ndarray:
    T = R.shape[-1]
    if T == 1:
        return np.full(R.shape[:-2], math.nan)
    c = np.arange(1, T)
    return (R[..., c, c] - R[..., 0, c]).sum(axis=-1) / (T - 1)


def _forgetting_batched(R: np.ndarray) -> np.ndarray:
    T = R.shape[-1]
    if T == 1:
        return np.full(R.shape[:-2], math.nan)
    return (R[..., 1:T, : T - 1].max(axis=-2) - R[..., T, : T - 1]).mean(axis=-1)


for _f, _b in ((acc, _acc_batched), (bwt, _bwt_batched), (plasticity, _plasticity_batched), (fwt, _fwt_batched),
               (forgetting, _forgetting_batched)):
    _f.batched = _b  # what statistics.batched attaches (metrics sits beside statistics, not above it)


# --------------------------------------------------------------------------- action metrics


def mean_actions(A) -> np.ndarray:
    """Mean actions per episode on each task after training through the last task:
    the final row ``A[T]``, shape ``(T,)``. Lower is better."""
    A = _check_A(A)
    return A[-1].copy()


def action_forgetting(A) -> float:
    """Action forgetting: mean over ``j < T`` of ``A[T, j] - min_{i in 1..T-1} A[i, j]``.

    Symmetric to :func:`forgetting` (actions are a cost, so the best earlier row is the
    minimum): how many more actions task ``j`` takes at the end than at its best after
    any earlier training stage. Lower is better; negative = it got cheaper later.
    Row 0 is excluded, as in :func:`forgetting`. ``T == 1``: returns ``nan``.
    """
    A = _check_A(A)
    T = A.shape[1]
    if T == 1:
        return math.nan
    best = A[1:T, : T - 1].min(axis=0)
    return float((A[T, : T - 1] - best).mean())


def action_ratio(A_method_final_row, A_pi_final_row) -> float:
    """Ratio of mean actions, method over pi alone: ``mean_j A_method[j] / mean_j A_pi[j]``.

    Aggregated as a ratio of means over tasks (not a mean of per-task ratios), so a
    cheap task cannot dominate and a failed task counts at ``max_actions`` on both
    sides. Below 1 = fewer actions than pi alone; the paper's "more than 2x fewer" is a
    ratio below 0.5. Example, paper Table 2 (LLfTC / RRT = 4/10, 200/200, 50/134, 51/99,
    200/200): all five tasks give 505/643 = 0.785; the three tasks both solve give
    105/243 = 0.432. To restrict to a subset of tasks, index both rows before calling.
    """
    m = _check_row(A_method_final_row, "A_method_final_row")
    p = _check_row(A_pi_final_row, "A_pi_final_row")
    if m.shape != p.shape:
        raise ValueError(
            f"A_method_final_row has {m.size} tasks but A_pi_final_row has {p.size}; expected the same "
            f"tasks in the same order. Fix: pass the final rows of matrices from the same task sequence."
        )
    denom = p.mean()
    if denom == 0.0:
        raise ValueError(
            f"A_pi_final_row = {p.tolist()} has mean 0; expected pi alone to take >= 1 action somewhere. "
            f"Fix: check that the pi-only run recorded actions (failures count at max_actions)."
        )
    return float(m.mean() / denom)


# --------------------------------------------------------------------------- bundles


def _to_python(v):
    if isinstance(v, np.ndarray):
        return [float(x) for x in v]
    return float(v)


def all_metrics(R, A, A_pi=None) -> dict:
    """Every matrix metric of one run, as plain Python floats (JSON-ready).

    Keys (fixed, :data:`METRIC_KEYS`): ``acc``, ``bwt``, ``plasticity``, ``fwt``, ``forgetting`` (floats),
    ``mean_actions`` (list of T floats, one per task, the final row of ``A``),
    ``action_forgetting`` (float), ``action_ratio_vs_pi`` (float; ``nan`` when ``A_pi``
    is None), ``task_just_trained`` and ``task_final`` (lists of T floats: ``R[j, j]`` per task,
    :func:`just_trained`, and the final row ``R[T, j]``). ``A_pi`` is pi alone's action matrix of the same shape as ``A`` (its final
    row is used) or directly its final row of length T. Undefined values are ``nan``.
    """
    R = _check_R(R)
    A = _check_A(A)
    if A.shape != R.shape:
        raise ValueError(
            f"A has shape {A.shape} but R has shape {R.shape}; expected the same (T+1, T) shape. "
            f"Fix: build both matrices from the same evaluations."
        )
    if A_pi is None:
        ratio = math.nan
    else:
        A_pi = _as_float_array(A_pi, "A_pi")
        if A_pi.ndim == 2:
            A_pi = _check_A(A_pi, "A_pi")[-1]
        ratio = action_ratio(A[-1], A_pi)
    out = {
        "acc": acc(R),
        "bwt": bwt(R),
        "plasticity": plasticity(R),
        "fwt": fwt(R),
        "forgetting": forgetting(R),
        "mean_actions": mean_actions(A),
        "action_forgetting": action_forgetting(A),
        "action_ratio_vs_pi": ratio,
        "task_just_trained": just_trained(R),
        "task_final": R[-1].copy(),
    }
    return {k: _to_python(out[k]) for k in METRIC_KEYS}


def cycle_metrics(R_cycles: Sequence, A_cycles: Sequence | None = None, A_pi=None) -> list[dict]:
    """Metrics of every cycle (epoch pass) of the cyclic protocol, one dict per cycle.

    ``R_cycles[c]`` is the ``(T+1, T)`` matrix of pass ``c`` (0-based): its row 0 is the
    evaluation before that pass (before any training for ``c = 0``; for ``c > 0`` the
    final row of pass ``c-1`` when nothing happens between passes), row ``i`` after the
    pass's training on task ``i``. So FWT of a later pass measures transfer to a task
    from the other tasks of that pass on top of what earlier passes left.
    Without ``A_cycles`` each dict has ``cycle`` (1-based), ``acc``, ``bwt``, ``plasticity``,
    ``fwt``, ``forgetting``; with ``A_cycles`` (one action matrix per pass) it also has the
    action keys of :func:`all_metrics`.
    """
    if isinstance(R_cycles, np.ndarray) and R_cycles.ndim == 2:
        raise ValueError(
            f"R_cycles is a single matrix of shape {R_cycles.shape}; expected a list of (T+1, T) matrices, "
            f"one per cycle. Fix: pass [R] for one cycle, or use all_metrics(R, A)."
        )
    if len(R_cycles) == 0:
        raise ValueError("R_cycles is empty; expected one (T+1, T) matrix per cycle. Fix: pass [R_1, R_2, ...].")
    if A_cycles is not None and len(A_cycles) != len(R_cycles):
        raise ValueError(
            f"A_cycles has {len(A_cycles)} matrices but R_cycles has {len(R_cycles)}; expected one action "
            f"matrix per cycle. Fix: pass matching lists."
        )
    out = []
    shape0 = None
    for c, R in enumerate(R_cycles):
        R = _check_R(R, f"R_cycles[{c}]")
        if shape0 is None:
            shape0 = R.shape
        elif R.shape != shape0:
            raise ValueError(
                f"R_cycles[{c}] has shape {R.shape} but R_cycles[0] has {shape0}; expected every cycle over "
                f"the same T tasks. Fix: evaluate every task in every cycle."
            )
        if A_cycles is None:
            d = {"acc": acc(R), "bwt": bwt(R), "plasticity": plasticity(R), "fwt": fwt(R),
                 "forgetting": forgetting(R)}
        else:
            d = all_metrics(R, _check_A(A_cycles[c], f"A_cycles[{c}]"), A_pi)
        out.append({"cycle": c + 1, **d})
    return out
