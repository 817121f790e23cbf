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
(RWalk) for forgetting; LIBERO (Liu et al. 2023, section 5) for FWT/NBT/AUC on
per-epoch curves; Wilson (1927) for the score interval; Continual World (Wolczyk et
al. 2021) for 90% percentile-bootstrap intervals over seeds with 4000 resamples.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = [
    "acc",
    "bwt",
    "fwt",
    "forgetting",
    "mean_actions",
    "action_forgetting",
    "action_ratio",
    "libero_fwt",
    "nbt",
    "auc",
    "wilson_interval",
    "bootstrap_interval",
    "cycle_metrics",
    "all_metrics",
]

METRIC_KEYS = (
    "acc",
    "bwt",
    "fwt",
    "forgetting",
    "mean_actions",
    "action_forgetting",
    "action_ratio_vs_pi",
)
"""The keys of :func:`all_metrics`, fixed: result files and leaderboards use them."""


# --------------------------------------------------------------------------- validation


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
    bad = np.argwhere(bad_mask)
    if not bad.size:
        return None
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


# --------------------------------------------------------------------------- LIBERO metrics


def _libero_prepare(c) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate ``c`` and return (frozen diagonal curves (K, E), e* (K,), c_{tau,k} (K, K))."""
    c = _as_float_array(c, "c")
    if c.ndim != 3 or c.shape[0] != c.shape[1] or c.shape[0] < 1 or c.shape[2] < 1:
        raise ValueError(
            f"c has shape {c.shape}; expected (K, K, E): c[i, j, e] = success on task j at checkpoint e "
            f"of training task i (K tasks, E evaluated checkpoints). Fix: stack one (K, E) block per "
            f"training stage, e.g. np.stack(per_stage, axis=0)."
        )
    K, _, _E = c.shape
    diag = c[np.arange(K), np.arange(K), :]  # (K, E): each task's own learning curve
    for k, e in zip(*np.nonzero(~np.isfinite(diag) | (diag < 0.0) | (diag > 1.0)), strict=True):
        raise ValueError(
            f"c[{k}, {k}, {e}] = {float(diag[k, e])!r}; expected a success rate in [0, 1] for every checkpoint of "
            f"the task being trained. Fix: evaluate task {k} at every checkpoint of its own training "
            f"(a rate, successes / episodes)."
        )
    e_star = diag.argmax(axis=1)  # numpy's argmax returns the FIRST maximum
    best = diag.max(axis=1)
    frozen = diag.copy()
    for k in range(K):
        frozen[k, e_star[k] :] = best[k]
    # c_{tau,k} = c[tau, k, e*_tau]: task k's success at the checkpoint that stage tau keeps
    later = c[np.arange(K), :, e_star]  # (K, K): row tau, column k
    for tau in range(K):
        for k in range(tau):
            v = later[tau, k]
            if not np.isfinite(v) or not 0.0 <= v <= 1.0:
                raise ValueError(
                    f"c[{tau}, {k}, {int(e_star[tau])}] = {float(v)!r}; expected a success rate in [0, 1]: task {k} "
                    f"evaluated at checkpoint e* = {int(e_star[tau])} of stage {tau}, the first checkpoint "
                    f"where task {tau} peaked. Fix: evaluate every earlier task at that checkpoint "
                    f"(simplest: at every checkpoint)."
                )
    return frozen, e_star, later


def libero_fwt(c) -> float:
    """LIBERO's forward transfer: ``FWT = 1/K sum_k FWT_k``, ``FWT_k = mean_e c_{k,k,e}``.

    Array layout (used by :func:`nbt` and :func:`auc` too): ``c`` has shape
    ``(K, K, E)``; ``c[i, j, e]`` is the success rate on task ``j`` at checkpoint ``e``
    of training on task ``i`` (0-based; checkpoints on a grid, LIBERO uses
    ``e in {0, 5, ..., 50}``, so ``E = 11`` with ``e = 0`` before any epoch of task ``i``).
    Following LIBERO, each task's curve is frozen at its best: with ``e*_k`` the first
    checkpoint where ``c[k, k, :]`` reaches its max ``c_{k,k}``, every ``e >= e*_k``
    counts as ``c_{k,k}``. Only ``c[k, k, :]`` and ``c[tau, k, e*_tau]`` (``k < tau``)
    are read; other entries (e.g. future tasks) may be ``nan``.
    Unlike GEM's FWT this is the area under a task's own learning curve, not a
    zero-shot transfer.
    """
    frozen, _, _ = _libero_prepare(c)
    return float(frozen.mean(axis=1).mean())


def nbt(c) -> float:
    """LIBERO's negative backward transfer (lower is better):
    ``NBT_k = 1/(K-k) sum_{tau>k} (c_{k,k} - c_{tau,k})`` with ``c_{tau,k} = c[tau, k, e*_tau]``.

    Layout of ``c`` as in :func:`libero_fwt`. The last task has no later task, so its
    ``NBT_K`` (0/0) is undefined; ``NBT`` here is the mean over the ``K - 1`` tasks that
    have one. (The paper prints ``1/K sum_k``; counting ``NBT_K = 0`` would give
    ``(K-1)/K`` of this value.) ``K == 1``: returns ``nan``.
    """
    frozen, _, later = _libero_prepare(c)
    K = frozen.shape[0]
    if K == 1:
        return math.nan
    best = frozen[:, -1]  # frozen curves end at c_{k,k}
    per_task = [float((best[k] - later[k + 1 :, k]).mean()) for k in range(K - 1)]
    return float(np.mean(per_task))


def auc(c) -> float:
    """LIBERO's area under the success curve:
    ``AUC = 1/K sum_k AUC_k``, ``AUC_k = 1/(K-k+1) (FWT_k + sum_{tau>k} c_{tau,k})``
    (1-based ``k``; for the last task ``AUC_K = FWT_K``). Layout of ``c`` as in
    :func:`libero_fwt`. Higher is better.
    """
    frozen, _, later = _libero_prepare(c)
    K = frozen.shape[0]
    fwt_k = frozen.mean(axis=1)
    per_task = [float((fwt_k[k] + later[k + 1 :, k].sum()) / (K - k)) for k in range(K)]
    return float(np.mean(per_task))


# --------------------------------------------------------------------------- intervals


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval for a success rate ``p = successes / n`` at normal quantile ``z``.

    Centre ``(p + z^2/2n) / (1 + z^2/n)``, half-width
    ``z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n)``; e.g. 8/10 at z = 1.96 gives
    (0.4902, 0.9433). ``n == 0``: returns ``(0.0, 1.0)``, no information, which is also
    the interval's limit as ``n -> 0``. Endpoints are clipped to ``[0, 1]`` against
    rounding.
    """
    if not (isinstance(n, (int, np.integer)) or (isinstance(n, float) and n.is_integer())) or n < 0:
        raise ValueError(
            f"n = {n!r}; expected a whole number of test episodes >= 0. Fix: pass the episode count, not a rate."
        )
    if not math.isfinite(float(successes)) or not 0 <= successes <= n:
        raise ValueError(
            f"successes = {successes!r} with n = {n!r}; expected 0 <= successes <= n. Fix: pass the "
            f"number of successful episodes (rate * n), not the rate."
        )
    if not math.isfinite(float(z)) or z <= 0:
        raise ValueError(f"z = {z!r}; expected a positive normal quantile (1.96 for 95%). Fix: pass z > 0.")
    n = int(n)
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def bootstrap_interval(values, n_resamples: int = 4000, confidence: float = 0.9, seed: int = 0) -> tuple[float, float]:
    """Percentile-bootstrap interval of the mean of ``values`` (e.g. one metric per seed).

    Draws ``n_resamples`` resamples of ``len(values)`` with replacement from
    ``numpy.random.default_rng(seed)``, takes each resample's mean, and returns the
    ``(1-confidence)/2`` and ``(1+confidence)/2`` quantiles (numpy's default linear
    interpolation). Defaults follow Continual World: 90%, 4000 resamples.
    Deterministic given ``seed``. One value ``v`` gives ``(v, v)``; so do equal values.
    """
    x = _as_float_array(values, "values")
    if x.ndim != 1 or x.size < 1:
        raise ValueError(
            f"values has shape {x.shape}; expected a non-empty 1-D sequence (one number per seed). "
            f"Fix: pass e.g. [metric_seed0, metric_seed1, ...]."
        )
    _check_finite(x, "values", "drop or re-run the seed whose metric is undefined (nan), e.g. BWT with T = 1.")
    if int(n_resamples) != n_resamples or n_resamples < 1:
        raise ValueError(f"n_resamples = {n_resamples!r}; expected a whole number >= 1. Fix: e.g. 4000.")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r}; expected a level in (0, 1). Fix: e.g. 0.9 for 90%.")
    if x.size == 1 or np.all(x == x[0]):
        return (float(x[0]), float(x[0]))
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(int(n_resamples), x.size))
    means = x[idx].mean(axis=1)
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(means, [alpha, 1.0 - alpha])
    return (float(low), float(high))


# --------------------------------------------------------------------------- bundles


def _to_python(v):
    if isinstance(v, np.ndarray):
        return [float(x) for x in v]
    return float(v)


def all_metrics(R, A, A_pi=None) -> dict:
    """Every matrix metric of one run, as plain Python floats (JSON-ready).

    Keys (fixed, :data:`METRIC_KEYS`): ``acc``, ``bwt``, ``fwt``, ``forgetting`` (floats),
    ``mean_actions`` (list of T floats, one per task, the final row of ``A``),
    ``action_forgetting`` (float), ``action_ratio_vs_pi`` (float; ``nan`` when ``A_pi``
    is None). ``A_pi`` is pi alone's action matrix of the same shape as ``A`` (its final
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
        "fwt": fwt(R),
        "forgetting": forgetting(R),
        "mean_actions": mean_actions(A),
        "action_forgetting": action_forgetting(A),
        "action_ratio_vs_pi": ratio,
    }
    return {k: _to_python(out[k]) for k in METRIC_KEYS}


def cycle_metrics(R_cycles: Sequence, A_cycles: Sequence | None = None, A_pi=None) -> list[dict]:
    """Metrics of every cycle (epoch pass) of the cyclic protocol, one dict per cycle.

    ``R_cycles[c]`` is the ``(T+1, T)`` matrix of pass ``c`` (0-based): its row 0 is the
    evaluation before that pass (before any training for ``c = 0``; for ``c > 0`` the
    final row of pass ``c-1`` when nothing happens between passes), row ``i`` after the
    pass's training on task ``i``. So FWT of a later pass measures transfer to a task
    from the other tasks of that pass on top of what earlier passes left.
    Without ``A_cycles`` each dict has ``cycle`` (1-based), ``acc``, ``bwt``, ``fwt``,
    ``forgetting``; with ``A_cycles`` (one action matrix per pass) it also has the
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
            d = {"acc": acc(R), "bwt": bwt(R), "fwt": fwt(R), "forgetting": forgetting(R)}
        else:
            d = all_metrics(R, _check_A(A_cycles[c], f"A_cycles[{c}]"), A_pi)
        out.append({"cycle": c + 1, **d})
    return out
