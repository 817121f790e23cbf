"""Evaluation: continual-learning metrics and their confidence intervals, as pure functions.

Owns the matrix metrics of a run (:mod:`~llftc_bench.evaluation.metrics`: ACC, BWT, FWT,
forgetting, action counts, per-cycle metrics), LIBERO's per-epoch metrics
(:mod:`~llftc_bench.evaluation.libero`), intervals, paired differences and aggregates over seeds and episodes
(:mod:`~llftc_bench.evaluation.statistics`),
the paper's Table 2 claims on a run's test episodes (:mod:`~llftc_bench.evaluation.claims`)
and their shared input checks (:mod:`~llftc_bench.evaluation.checks`). Functions of numpy
arrays, lists and result records (read through their attributes) only: imports numpy and no
package of llftc_bench outside this one.
"""
