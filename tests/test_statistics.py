"""Two-level bootstrap, paired differences, IQM and probability of improvement, on
hand-made episode sets whose answers follow from the binomial distribution or by hand."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from llftc_bench.evaluation import metrics as M
from llftc_bench.evaluation.claims import completed
from llftc_bench.evaluation.metrics import acc
from llftc_bench.evaluation.statistics import (
    iqm,
    paired_difference,
    paired_statistic,
    probability_of_improvement,
    two_level_bootstrap,
)


def first_cell(m: np.ndarray) -> float:
    return float(m[0])


def test_one_seed_is_the_binomial_bootstrap_of_its_episodes():
    # 7 of 10 successes: a resample's rate is Binomial(10, 0.7) / 10, whose 5% and 95%
    # quantiles are 5/10 and 9/10 (P(X <= 4) = 0.047, P(X <= 5) = 0.150, P(X <= 8) = 0.851,
    # P(X <= 9) = 0.972: far from the 0.05 and 0.95 cuts for 20000 resamples)
    x = np.array([[[1, 1, 1, 1, 1, 1, 1, 0, 0, 0]]])  # (1 seed, 1 cell, 10 episodes)
    assert stats.binom.ppf(0.05, 10, 0.7) == 5 and stats.binom.ppf(0.95, 10, 0.7) == 9
    iv = two_level_bootstrap(x, first_cell, n_resamples=20000)
    assert (iv.value, iv.low, iv.high, iv.seeds, iv.episodes) == (0.7, 0.5, 0.9, 1, 10)


def test_seeds_are_resampled_before_episodes():
    # seed 0 fails every episode, seed 1 succeeds in every one: only the seed draw varies;
    # the mean of two drawn seeds is 0, 0.5 or 1 with probabilities 1/4, 1/2, 1/4
    x = np.array([[[0, 0, 0]], [[1, 1, 1]]])
    iv = two_level_bootstrap(x, first_cell, n_resamples=4000)
    assert (iv.value, iv.low, iv.high) == (0.5, 0.0, 1.0)


def test_constant_outcomes_give_a_zero_width_interval():
    x = np.ones((3, 2, 5))
    iv = two_level_bootstrap(x, lambda m: float(m.mean()))
    assert (iv.value, iv.low, iv.high) == (1.0, 1.0, 1.0)


def test_the_point_is_the_mean_over_seeds_of_the_metric_of_cell_means():
    # 2 seeds of a (T + 1) x T = 3 x 2 success matrix with 2 episodes per cell
    rng = np.random.default_rng(3)
    x = rng.integers(0, 2, size=(2, 3, 2, 2)).astype(float)
    by_hand = (acc(x[0].mean(axis=-1)) + acc(x[1].mean(axis=-1))) / 2  # ACC = mean of the last row
    iv = two_level_bootstrap(x, acc, n_resamples=200)
    assert iv.value == pytest.approx(by_hand)
    assert iv.low <= iv.value <= iv.high


def test_a_method_against_itself_differs_by_exactly_zero():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 2, size=(5, 3, 2, 10)).astype(float)
    d = paired_difference(a, a.copy(), acc, n_resamples=500)
    assert (d.value, d.low, d.high) == (0.0, 0.0, 0.0)
    assert not d.distinguishable


def test_pairing_cancels_what_both_methods_share():
    # b equals a but for one episode that a completes and b does not: the difference of a
    # resample is k / 10 with k ~ Binomial(10, 0.1) draws of that episode, so the paired 90%
    # interval is [0, 0.3] (P(k = 0) = 0.349; P(k <= 2) = 0.930, P(k <= 3) = 0.987)
    a = np.array([[[1, 0, 1, 1, 0, 1, 0, 1, 1, 1]]], dtype=float)
    b = a.copy()
    b[0, 0, 0] = 0
    d = paired_difference(a, b, first_cell, n_resamples=20000)
    assert (d.value, d.low, d.high) == (pytest.approx(0.1), 0.0, pytest.approx(0.3))
    assert not d.distinguishable  # the interval holds 0


def test_all_against_nothing_is_distinguishable():
    d = paired_difference(np.ones((3, 1, 4)), np.zeros((3, 1, 4)), first_cell)
    assert (d.value, d.low, d.high) == (1.0, 1.0, 1.0) and d.distinguishable


def test_paired_statistic_of_a_difference_is_paired_difference():
    # the same draws (seed 0) for the same two arrays: the same interval (the point is a mean
    # of differences here, a difference of means there: equal to rounding)
    rng = np.random.default_rng(3)
    a, b = (rng.integers(0, 2, size=(4, 3, 2, 6)).astype(float) for _ in range(2))
    got = paired_statistic([a, b], lambda ma, mb: acc(ma) - acc(mb), n_resamples=300)
    ref = paired_difference(a, b, acc, n_resamples=300)
    assert got.value == pytest.approx(ref.value, abs=1e-12) and got.value != 0.0
    assert (got.low, got.high, got.seeds, got.episodes) == pytest.approx((ref.low, ref.high, ref.seeds, ref.episodes),
                                                                        abs=1e-12)
    assert got.low < got.high


def test_paired_statistic_resamples_every_array_with_the_same_indices():
    # b = 2 a episode by episode: every resample's ratio of sums is exactly 1/2 when paired
    # (independent draws for the two arrays would scatter it)
    a = np.random.default_rng(4).integers(1, 9, size=(3, 2, 5)).astype(float)
    r = paired_statistic([a, 2 * a], lambda ma, mb: float(ma.sum() / mb.sum()), n_resamples=500)
    assert (r.value, r.low, r.high, r.seeds, r.episodes) == (0.5, 0.5, 0.5, 3, 5)


def test_paired_statistic_skips_undefined_seeds_only_when_asked():
    # seed 1's ratio is 0 / 0: left out, the mean is seed 0's 1/2; else NaN propagates
    a = np.array([[[1.0, 1.0]], [[0.0, 0.0]]])
    b = np.array([[[2.0, 2.0]], [[0.0, 0.0]]])

    def ratio(ma, mb):
        return float(ma.sum() / mb.sum()) if mb.sum() > 0 else float("nan")

    kept = paired_statistic([a, b], ratio, n_resamples=200, skip_undefined=True)
    assert (kept.value, kept.low, kept.high) == (0.5, 0.5, 0.5)
    assert np.isnan(paired_statistic([a, b], ratio, n_resamples=200).value)
    none = paired_statistic([a[1:], b[1:]], ratio, n_resamples=50, skip_undefined=True)
    assert np.isnan(none.value) and np.isnan(none.low) and np.isnan(none.high)


def test_rows_with_the_same_episodes_give_bwt_of_exactly_zero():
    # like `single`: R[j..T, j] are the same per-episode outcomes (the task's model is
    # frozen after it), rows before j differ; paired episodes make every resample's BWT 0
    rng = np.random.default_rng(5)
    S, T, E = 6, 4, 10
    x = rng.integers(0, 2, size=(S, T + 1, T, E)).astype(float)
    for j in range(T):
        x[:, j + 2:, j, :] = x[:, j + 1: j + 2, j, :]
    iv = two_level_bootstrap(x, M.bwt, n_resamples=2000)
    assert (iv.value, iv.low, iv.high) == (0.0, 0.0, 0.0)
    same = np.repeat(x[:, -1:], T + 1, axis=1)  # every row the last: forgetting 0 in every resample too
    f = two_level_bootstrap(same, M.forgetting, n_resamples=2000)
    assert (f.value, f.low, f.high) == (0.0, 0.0, 0.0)


def test_a_column_draws_its_episodes_once_for_every_row():
    # one run, T = 2, four test episodes; column 0 after task 1: [1, 0, 0, 0], after task 2:
    # [1, 1, 0, 0]. Paired, episode e contributes d_e = [0, 1, 0, 0], so a resample's BWT is
    # k / 4 with k ~ Binomial(4, 1/4): P(k = 0) = 0.316, P(k <= 1) = 0.738, P(k <= 2) = 0.949,
    # the 80% interval [0, 0.5]. Drawn separately per row it would be X/4 - Y/4 with
    # X ~ Bin(4, 1/2), Y ~ Bin(4, 1/4): [-0.25, 0.75] (P(X - Y <= -2) = 0.031, <= -1: 0.128;
    # <= 2: 0.875, <= 3: 0.980).
    x = np.zeros((1, 3, 2, 4))
    x[0, 1, 0] = [1, 0, 0, 0]
    x[0, 2, 0] = [1, 1, 0, 0]
    assert stats.binom.cdf(0, 4, 0.25) > 0.1 and stats.binom.cdf(1, 4, 0.25) < 0.9 < stats.binom.cdf(2, 4, 0.25)
    iv = two_level_bootstrap(x, M.bwt, n_resamples=20000, confidence=0.8)
    assert (iv.value, iv.low, iv.high) == (0.25, 0.0, 0.5)


def _old_paired_difference(a, b, metric, n_resamples, seed=0):
    """The per-resample loop the vectorised bootstrap replaced, for cells of one row."""
    rng = np.random.default_rng(seed)
    S, E = a.shape[0], a.shape[-1]
    out = []
    for _ in range(n_resamples):
        s = rng.integers(0, S, size=S)
        e = rng.integers(0, E, size=(S, *a.shape[1:-1], E))
        ma, mb = (np.take_along_axis(v[s], e, axis=-1).mean(axis=-1) for v in (a, b))
        out.append(np.mean([metric(m) for m in ma]) - np.mean([metric(m) for m in mb]))
    return tuple(float(q) for q in np.quantile(out, [0.05, 0.95]))


@pytest.mark.parametrize("S", [1, 4])
def test_one_row_of_cells_draws_what_the_per_resample_loop_drew(S):
    # results.json's combined-vs-pi interval is a one-row paired difference (one run, T tasks):
    # its bits must not change with the vectorised bootstrap
    rng = np.random.default_rng(6)
    a, b = (rng.integers(0, 2, size=(S, 5, 10)).astype(float) for _ in range(2))
    iv = paired_difference(a, b, np.mean, n_resamples=2000)
    assert (iv.low, iv.high) == _old_paired_difference(a, b, np.mean, 2000)


def test_batched_metrics_equal_their_scalar_forms():
    R = np.random.default_rng(7).random((3, 4, 5, 4))  # (3 x 4) stacks of 5 x 4 matrices
    for f in (M.acc, M.bwt, M.plasticity, M.fwt, M.forgetting):
        want = np.array([[f(r) for r in row] for row in R])
        assert np.allclose(f.batched(R), want, rtol=0, atol=1e-15), f.__name__
        assert np.isnan(f.batched(R[..., :2, :1])).all() == (f not in (M.acc, M.plasticity))


def test_a_metric_without_a_batched_form_gives_the_same_interval():
    x = np.random.default_rng(8).integers(0, 2, size=(5, 4, 3, 6)).astype(float)
    fast = two_level_bootstrap(x, M.bwt, n_resamples=300)
    slow = two_level_bootstrap(x, lambda m: M.bwt(m), n_resamples=300)
    assert (slow.value, slow.low, slow.high) == pytest.approx((fast.value, fast.low, fast.high), abs=1e-12)


def test_a_threshold_statistic_resamples_runs_only():
    # 10 runs, each of 5 tasks at 5/10: every run completes 5. Resampling each cell's episodes,
    # a cell stays >= 0.5 with P(Binomial(10, 0.5) >= 5) = 0.623, so the resampled counts sit
    # near 3.1 and the interval excludes the estimate; over runs only it is exactly [5, 5]
    x = np.tile(np.array([1.0] * 5 + [0.0] * 5), (10, 5, 1))
    assert stats.binom.sf(4, 10, 0.5) == pytest.approx(0.623, abs=1e-3)
    plug_in = two_level_bootstrap(x, completed, n_resamples=2000)
    assert plug_in.value == 5.0 and plug_in.high < 4.0
    runs = two_level_bootstrap(x, completed, n_resamples=2000, resample_episodes=False)
    assert (runs.value, runs.low, runs.high) == (5.0, 5.0, 5.0)
    # two runs completing 1 and 0 tasks: the mean of two drawn runs is 0, 0.5 or 1 (1/4, 1/2, 1/4)
    y = np.zeros((2, 1, 4))
    y[0, 0, :2] = 1
    two = two_level_bootstrap(y, completed, n_resamples=4000, resample_episodes=False)
    assert (two.value, two.low, two.high) == (0.5, 0.0, 1.0)


def test_iqm_by_hand_and_against_scipy():
    assert iqm([8, 1, 7, 2, 6, 3, 5, 4]) == 4.5  # cut 2 at each end: mean(3, 4, 5, 6)
    v = np.random.default_rng(1).normal(size=23)
    assert iqm(v) == pytest.approx(stats.trim_mean(v, 0.25))


def test_probability_of_improvement_by_hand():
    # task 0: pairs (1 vs 2), (3 vs 2) -> 1 of 2 wins; task 1: (5 vs 5) tie, (6 vs 5) win -> 0.75
    x = [[1, 5], [3, 6]]
    y = [[2, 5]]
    assert probability_of_improvement(x, y) == pytest.approx((0.5 + 0.75) / 2)
    assert probability_of_improvement(y, y) == 0.5


@pytest.mark.parametrize("call, match", [
    (lambda: two_level_bootstrap(np.ones(3), first_cell), "expected \\(seeds, \\*cells, episodes\\)"),
    (lambda: two_level_bootstrap(np.full((1, 1, 2), np.nan), first_cell), "NaN or inf"),
    (lambda: paired_difference(np.ones((2, 1, 3)), np.ones((2, 1, 4)), first_cell), "the same seeds"),
    (lambda: paired_statistic([np.ones((2, 1, 3)), np.ones((2, 1, 4))], lambda a, b: 0.0), "of one shape"),
    (lambda: two_level_bootstrap(np.ones((1, 1, 2)), first_cell, confidence=1.5), "confidence = 1.5"),
    (lambda: probability_of_improvement([[1, 2]], [[1]]), "the same tasks"),
    (lambda: iqm([]), "one or more finite scores"),
])
def test_bad_input_names_the_value(call, match):
    with pytest.raises(ValueError, match=match):
        call()
