"""Confidence intervals: Wilson's score interval for a success rate (Wilson 1927) and the
percentile bootstrap of a mean over seeds (Continual World, Wolczyk et al. 2021: 90%,
4000 resamples)."""

from __future__ import annotations

import math

import numpy as np

from llftc_bench.evaluation.checks import _as_float_array, _check_finite

__all__ = ["wilson_interval", "bootstrap_interval"]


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
