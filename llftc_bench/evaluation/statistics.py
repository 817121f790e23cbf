"""Intervals over seeds and episodes, paired differences and rliable's aggregates.

- :func:`wilson_interval`: Wilson's score interval for one cell's success rate (Wilson 1927).
- :func:`bootstrap_interval`: the percentile bootstrap of a mean over seeds (Continual World,
  Wolczyk et al. 2021: 90%, 4000 resamples).

A benchmark number here stands on two levels of randomness: the run's seed (what was
learned) and the test episodes within a run (where each episode starts). The functions
take per-episode outcomes as an array ``x`` of shape ``(S, *cells, E)``: ``S`` seeds,
any cell shape (``(T + 1, T)`` for a success matrix R), ``E`` test episodes per cell, and
a ``metric`` that maps one seed's cell means (shape ``cells``) to a number (e.g.
:func:`llftc_bench.evaluation.metrics.acc` of R).

- :func:`two_level_bootstrap`: resample seeds (runs) with replacement, then, within each
  drawn run, the test episodes of each column with replacement, ONCE: the draw is reused in
  every row of that column. A column's test episodes are the same test seeds in every row
  (after each task, and before training), so R[i, j] and R[T, j] of a run are paired
  outcomes of the same starts; drawing them separately would add the episode noise of both
  to BWT and forgetting (too wide) and, through the max of forgetting, bias it upward. With
  the draw shared, a column whose outcomes are the same in two rows (``single``: R[j..T, j])
  contributes exactly 0 to their difference in every resample. The statistic is the mean
  over the drawn runs of ``metric``. Percentile interval (Continual World: 90%, 4000
  resamples).
- :func:`paired_difference`: the same for ``metric(a) - metric(b)`` of two methods run on
  the same seeds and the same test episode seeds, resampling both with the same run and
  episode indices (that is what makes it paired: an episode that is hard for both cancels
  out). ``distinguishable`` is False when the interval holds 0.
- :func:`paired_statistic`: the same resampling for any statistic of several such arrays
  (e.g. a ratio of two methods' actions): the mean over seeds of ``metric(*cell means)``.
- Threshold statistics (``resample_episodes=False``): a statistic that counts cells at or
  above a threshold (tasks completed: success >= 0.5) is not smooth in the episodes, and
  its plug-in percentile interval is not centred on it: a 5/10 cell counts as completed,
  but a resample of its 10 episodes stays >= 0.5 with probability 0.62 only, so the
  resampled counts sit below the estimate and the interval can exclude it (pi's 4.40 tasks
  on `paper` get [3.60, 4.30] that way). Such a statistic resamples runs only, each run's
  count as measured on its test episodes: the interval is over seeds and task orders, the
  percentile interval of a plain mean (which holds it on every committed board; the
  leaderboard refuses a triple that does not), and the test-episode noise of each cell is
  not in it.
- Vectorised: all resamples' indices are drawn first (resample by resample, runs then
  episodes), the cell means of all resamples and runs are gathered in chunks, and a metric
  with a ``batched`` attribute (:func:`batched`; the metrics of
  :mod:`llftc_bench.evaluation.metrics` have one) is applied to all of them in one call.
- :func:`iqm` and :func:`probability_of_improvement`: the interquartile mean and
  P(X > Y) of Agarwal et al., "Deep Reinforcement Learning at the Edge of the Statistical
  Precipice" (NeurIPS 2021, the rliable library), section 4, written with NumPy (a few lines
  each; rliable itself would add its dependencies for them).

Every function is deterministic given ``seed`` (NumPy's ``default_rng``).
"""
from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from llftc_bench.evaluation.checks import _as_float_array, _check_finite

Metric = Callable[[np.ndarray], float]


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


@dataclass(frozen=True)
class Interval:
    """A point estimate with its percentile-bootstrap interval, and what stands behind it."""

    value: float
    low: float
    high: float
    seeds: int
    episodes: int  # test episodes per cell and seed

    @property
    def distinguishable(self) -> bool:
        """For a difference: the interval excludes 0 (the two methods can be told apart)."""
        return not (self.low <= 0.0 <= self.high)


def _episodes(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim < 2 or a.shape[0] < 1 or a.shape[-1] < 1:
        raise ValueError(f"{name} has shape {a.shape}; expected (seeds, *cells, episodes) with at least one seed "
                         "and one episode, e.g. (5, T + 1, T, 10) for 5 seeds of a success matrix with 10 episodes "
                         "per cell")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} holds NaN or inf; expected per-episode outcomes (0/1 successes or counts). "
                         "Fix: drop cells that were not tested before calling")
    return a


def _check_level(n_resamples: int, confidence: float) -> None:
    if int(n_resamples) != n_resamples or n_resamples < 1:
        raise ValueError(f"n_resamples = {n_resamples!r}; expected a whole number >= 1, e.g. 4000")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r}; expected a level in (0, 1), e.g. 0.9 for 90%")


def batched(vectorised: Callable[..., np.ndarray]):
    """Decorator: attach ``vectorised`` to a metric as its ``batched`` attribute.

    ``vectorised`` takes the same arguments with any leading axes (``(..., *cells)`` each)
    and returns the metric of every leading index at once (shape ``(...)``). The bootstraps
    call it on all resamples and seeds together, which is what makes a board's intervals
    take seconds instead of a Python call per resample and seed; a metric without it is
    called once per (resample, seed), with the same numbers, only slower."""
    def attach(metric):
        metric.batched = vectorised
        return metric
    return attach


def _apply(metric: Callable[..., float], means: list[np.ndarray], ncells: int) -> np.ndarray:
    """``metric`` of every leading index of ``means`` (each ``(..., *cells)``, ``ncells`` cell axes)."""
    fb = getattr(metric, "batched", None)
    if fb is None and metric is np.mean and len(means) == 1:
        return means[0].mean(axis=tuple(range(-ncells, 0)))
    if fb is not None:
        return np.asarray(fb(*means), dtype=float)
    lead = means[0].shape[: means[0].ndim - ncells]
    flat = [m.reshape(-1, *m.shape[len(lead):]) for m in means]
    return np.array([metric(*per) for per in zip(*flat, strict=True)], dtype=float).reshape(lead)


#: the most episode outcomes one chunk of resamples gathers at once (about 32 MB of float64)
_CHUNK = 4_000_000


@functools.lru_cache(maxsize=4)
def _draws(S: int, T: int, E: int, n_resamples: int, seed: int, episodes: bool):
    """The resamples for ``default_rng(seed)``: the drawn runs ``(n, S)``; with ``episodes``, how
    often each test episode was drawn, ``(n, S, T, E, 1)`` (per drawn run and column, drawn once for
    every row). Drawn resample by resample, runs then episodes, so that cells of one row (``(S, T, E)``
    outcomes) draw what one draw per cell did. Cached (read-only): a board's bootstraps share their
    shape and seed, so they drew the same indices anyway, and drawing them once per board instead of
    once per statistic saves the Python loop's 0.1 s a time."""
    rng = np.random.default_rng(seed)
    n = int(n_resamples)
    if not episodes:
        seeds, counts = rng.integers(0, S, size=(n, S)), None
    else:
        seeds = np.empty((n, S), dtype=np.intp)
        eps = np.empty((n, S, T, E), dtype=np.intp)
        for k in range(n):
            seeds[k] = rng.integers(0, S, size=S)
            eps[k] = rng.integers(0, E, size=(S, T, E))
        flat = (np.arange(n * S * T)[:, None] * E + eps.reshape(-1, E)).ravel()
        counts = np.bincount(flat, minlength=n * S * T * E).reshape(n, S, T, E, 1).astype(float)
        counts.flags.writeable = False
    seeds.flags.writeable = False
    return seeds, counts


def _resampled_stats(arrays: list[np.ndarray], stat: Callable[[list[np.ndarray]], np.ndarray],
                     n_resamples: int, seed: int, episodes: bool = True) -> np.ndarray:
    """``stat`` (drawn runs' cell means of each array, each ``(c, S, *cells)`` -> ``(c,)``) of every
    resample, with the same run and episode indices for every array (paired).

    A run's column ``j`` holds the same test episodes in every row (its test seeds depend on the
    run's seed, the task and the episode number only), so the episodes of a drawn run are drawn
    once per column and reused in every row: R[i, j] and R[T, j] stay paired, and a column whose
    outcomes are the same in two rows differs by exactly 0 in every resample. ``episodes`` False:
    runs only, each run's cell means as measured.

    A drawn cell's mean is its episodes weighted by how often each was drawn, over ``E``: one
    matrix product per chunk of resamples, several times faster than gathering the drawn episodes.
    The weights are whole numbers, so on whole-number outcomes (successes, action counts) it is the
    mean of the drawn episodes to the bit."""
    a0 = arrays[0]
    S, E, cells = a0.shape[0], a0.shape[-1], a0.shape[1:-1]
    T = cells[-1]
    seeds, counts = _draws(S, T, E, int(n_resamples), int(seed), bool(episodes))
    if counts is None:
        return stat([a.mean(axis=-1)[seeds] for a in arrays])
    # (S, T, rows, E): a column's rows side by side, so that one product weights them all
    by_column = [np.ascontiguousarray(np.moveaxis(a.reshape(S, -1, T, E), 2, 1)) for a in arrays]
    chunk = max(1, _CHUNK // max(1, a0.size))
    out = []
    for k in range(0, seeds.shape[0], chunk):
        s, w = seeds[k: k + chunk], counts[k: k + chunk]
        means = [np.moveaxis(np.matmul(a[s], w)[..., 0], 2, 3).reshape(s.shape[0], S, *cells) / E for a in by_column]
        out.append(stat(means))
    return np.concatenate(out)


def _interval(point: float, stats: np.ndarray, confidence: float, S: int, E: int) -> Interval:
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(stats, [alpha, 1.0 - alpha])
    return Interval(float(point), float(low), float(high), S, E)


def two_level_bootstrap(x, metric: Metric, n_resamples: int = 4000, confidence: float = 0.9,
                        seed: int = 0, resample_episodes: bool = True) -> Interval:
    """The mean over seeds of ``metric(cell means)`` with its two-level percentile interval.

    ``x``: per-episode outcomes, shape ``(S, *rows, T, E)`` (see the module docstring), episode
    ``e`` of column ``t`` the same test episode in every row. ``resample_episodes`` False: runs
    only (for a threshold statistic, see the module docstring).
    """
    a = _episodes(x, "x")
    _check_level(n_resamples, confidence)
    n = a.ndim - 2

    def stat(means: list[np.ndarray]) -> np.ndarray:
        return _apply(metric, means, n).mean(axis=-1)

    point = float(stat([a.mean(axis=-1)]))
    stats = _resampled_stats([a], stat, n_resamples, seed, resample_episodes)
    return _interval(point, stats, confidence, a.shape[0], a.shape[-1])


def paired_difference(a, b, metric: Metric, n_resamples: int = 4000, confidence: float = 0.9,
                      seed: int = 0, resample_episodes: bool = True) -> Interval:
    """``mean_s metric(a_s) - mean_s metric(b_s)`` with its paired two-level interval.

    ``a`` and ``b``: per-episode outcomes of two methods, the same shape ``(S, *cells, E)``,
    seed ``s`` and episode ``e`` of one the same seed and test episode seed as of the other.
    """
    A, B = _episodes(a, "a"), _episodes(b, "b")
    if A.shape != B.shape:
        raise ValueError(f"a has shape {A.shape}, b {B.shape}: a paired difference needs the same seeds, cells and "
                         "test episodes for both. Fix: compare runs of one config that differ only in the method")
    _check_level(n_resamples, confidence)
    n = A.ndim - 2

    def stat(means: list[np.ndarray]) -> np.ndarray:
        return _apply(metric, [means[0]], n).mean(axis=-1) - _apply(metric, [means[1]], n).mean(axis=-1)

    point = float(stat([A.mean(axis=-1), B.mean(axis=-1)]))
    stats = _resampled_stats([A, B], stat, n_resamples, seed, resample_episodes)
    return _interval(point, stats, confidence, A.shape[0], A.shape[-1])


def paired_statistic(arrays, metric: Callable[..., float], n_resamples: int = 4000, confidence: float = 0.9,
                     seed: int = 0, skip_undefined: bool = False, resample_episodes: bool = True) -> Interval:
    """``mean_s metric(x1_s, x2_s, ...)`` with its paired two-level interval.

    ``arrays``: per-episode arrays ``x1, x2, ...`` of one shape ``(S, *cells, E)``, episode
    ``e`` of cell ``c`` of seed ``s`` the same test episode in each (e.g. two methods'
    outcomes and their action counts); every resample draws the same seed and episode
    indices for all of them, as :func:`paired_difference` does for two. ``metric`` maps one
    seed's cell means of each array (shape ``cells`` each) to a number.

    ``skip_undefined``: a seed whose ``metric`` is NaN (e.g. a ratio over no pair) is left out
    of the mean over seeds, in the point estimate and in each resample, and a resample with
    no defined seed is left out of the quantiles; all NaN gives NaN. Off, a NaN propagates.
    """
    xs = [_episodes(a, f"arrays[{i}]") for i, a in enumerate(arrays)]
    if not xs or any(x.shape != xs[0].shape for x in xs):
        raise ValueError(f"arrays have shapes {[x.shape for x in xs]}: a paired statistic needs one or more arrays "
                         "of one shape (seeds, *cells, episodes). Fix: align them on the same seeds and test episodes")
    _check_level(n_resamples, confidence)
    n = xs[0].ndim - 2

    def stat(means: list[np.ndarray]) -> np.ndarray:
        v = _apply(metric, means, n)
        if not skip_undefined:
            return v.mean(axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            k = (~np.isnan(v)).sum(axis=-1)
            return np.where(k > 0, np.nansum(v, axis=-1) / np.maximum(k, 1), math.nan)

    point = float(stat([x.mean(axis=-1) for x in xs]))
    stats = _resampled_stats(xs, stat, n_resamples, seed, resample_episodes)
    if skip_undefined:
        stats = stats[~np.isnan(stats)]
        if stats.size == 0 or math.isnan(point):
            return Interval(math.nan, math.nan, math.nan, xs[0].shape[0], xs[0].shape[-1])
    return _interval(point, stats, confidence, xs[0].shape[0], xs[0].shape[-1])


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle 50% of ``values`` (rliable's IQM, with
    scipy's ``trim_mean(values, 0.25)`` convention: ``floor(n / 4)`` values cut at each end)."""
    v = np.sort(np.asarray(values, dtype=float).ravel())
    if v.size == 0 or not np.isfinite(v).all():
        raise ValueError(f"values = {values!r}; expected one or more finite scores (one per run)")
    k = v.size // 4
    return float(v[k: v.size - k].mean())


def probability_of_improvement(x, y) -> float:
    """P(X > Y) + P(X = Y) / 2 averaged over tasks (rliable, section 4.3: the Mann-Whitney
    U statistic over all pairs of runs, task by task).

    ``x``: scores of method X, shape ``(runs_x, tasks)``; ``y``: of method Y, ``(runs_y, tasks)``.
    """
    X, Y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if X.ndim != 2 or Y.ndim != 2 or X.shape[1] != Y.shape[1] or 0 in X.shape or 0 in Y.shape:
        raise ValueError(f"x has shape {X.shape}, y {Y.shape}; expected (runs, tasks) each, with the same tasks")
    gt = (X[:, None, :] > Y[None, :, :]).mean(axis=(0, 1))
    eq = (X[:, None, :] == Y[None, :, :]).mean(axis=(0, 1))
    return float((gt + 0.5 * eq).mean())
