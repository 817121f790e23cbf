"""LIBERO's metrics on per-epoch curves (Liu et al. 2023, "LIBERO", section 5): FWT, NBT, AUC.

``c`` is the ``(K, K, E)`` array of success rates: ``c[tau, k, e]`` is the rate on task
``k`` after epoch ``e`` of training on task ``tau`` (only ``tau >= k`` is read). Bad input
raises ``ValueError`` naming the value, what was expected, and the fix.
"""

from __future__ import annotations

import math

import numpy as np

from llftc_bench.evaluation.checks import _as_float_array

__all__ = ["libero_fwt", "nbt", "auc"]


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
