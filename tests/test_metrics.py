"""Metrics against numbers worked out by hand (arithmetic in the comments) or by an
independent reference (scipy, Newcombe 1998's published table, exact enumeration)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.stats

from llftc_bench.evaluation.libero import auc, libero_fwt, nbt
from llftc_bench.evaluation.metrics import (
    METRIC_KEYS,
    acc,
    action_forgetting,
    action_ratio,
    all_metrics,
    bwt,
    cycle_metrics,
    forgetting,
    fwt,
    mean_actions,
)
from llftc_bench.evaluation.statistics import bootstrap_interval, wilson_interval

approx = pytest.approx

# ----------------------------------------------------------------------------- 3 tasks
# Rows: 0 = before training, i = after task i. Columns: tasks 1..3.
R3 = np.array(
    [
        [0.1, 0.0, 0.2],
        [0.8, 0.95, 0.3],
        [0.6, 0.9, 0.4],
        [0.5, 0.7, 1.0],
    ]
)
# ACC = (0.5 + 0.7 + 1.0) / 3 = 2.2 / 3 = 0.733333
# BWT = [(R[3,1]-R[1,1]) + (R[3,2]-R[2,2])] / 2 = [(0.5-0.8) + (0.7-0.9)] / 2 = -0.5 / 2 = -0.25
#   (GEM code, / T: -0.5 / 3 = -0.1667)
# FWT = [(R[1,2]-R[0,2]) + (R[2,3]-R[0,3])] / 2 = [(0.95-0.0) + (0.4-0.2)] / 2 = 1.15 / 2 = 0.575
# forgetting: task 1: max(0.8, 0.6) - 0.5 = 0.3; task 2: max(0.95, 0.9) - 0.7 = 0.25
#   -> (0.3 + 0.25) / 2 = 0.275   (Avalanche's R[j,j] variant: (0.3 + 0.2) / 2 = 0.25 = -BWT)
A3 = np.array(
    [
        [200, 200, 180],
        [40, 190, 170],
        [60, 30, 150],
        [80, 50, 20],
    ],
    dtype=float,
)
# mean_actions = final row = [80, 50, 20]
# action_forgetting: task 1: 80 - min(40, 60) = 40; task 2: 50 - min(190, 30) = 20 -> (40+20)/2 = 30
A3_PI = np.array([100.0, 100.0, 100.0])
# action ratio = mean(80, 50, 20) / mean(100, 100, 100) = 50 / 100 = 0.5

# ----------------------------------------------------------------------------- 5 tasks
# Task 5 is never solved (column of zeros); task 4 ends better than it ever was.
R5 = np.array(
    [
        [0.0, 0.1, 0.0, 0.2, 0.0],
        [0.6, 0.2, 0.0, 0.2, 0.0],
        [0.4, 0.8, 0.1, 0.3, 0.0],
        [0.5, 0.6, 0.9, 0.3, 0.0],
        [0.2, 0.9, 0.7, 0.5, 0.0],
        [0.3, 0.8, 0.5, 0.6, 0.0],
    ]
)
# ACC = (0.3 + 0.8 + 0.5 + 0.6 + 0.0) / 5 = 2.2 / 5 = 0.44
# BWT: (0.3-0.6) + (0.8-0.8) + (0.5-0.9) + (0.6-0.5) = -0.3 + 0 - 0.4 + 0.1 = -0.6; / 4 = -0.15
#   (GEM code, / T: -0.6 / 5 = -0.12)
# FWT: (R[1,2]-R[0,2]) + (R[2,3]-R[0,3]) + (R[3,4]-R[0,4]) + (R[4,5]-R[0,5])
#    = (0.2-0.1) + (0.1-0.0) + (0.3-0.2) + (0.0-0.0) = 0.3; / 4 = 0.075
# forgetting (max over rows 1..4):
#   task 1: max(0.6, 0.4, 0.5, 0.2) - 0.3 = 0.3
#   task 2: max(0.2, 0.8, 0.6, 0.9) - 0.8 = 0.1     (peak after task 4, not at R[2,2])
#   task 3: max(0.0, 0.1, 0.9, 0.7) - 0.5 = 0.4
#   task 4: max(0.2, 0.3, 0.3, 0.5) - 0.6 = -0.1    (not clipped)
#   -> (0.3 + 0.1 + 0.4 - 0.1) / 4 = 0.7 / 4 = 0.175
A5 = np.array(
    [
        [200, 180, 200, 150, 200],
        [50, 170, 200, 150, 200],
        [90, 40, 190, 140, 200],
        [70, 60, 30, 140, 200],
        [120, 35, 55, 80, 200],
        [100, 45, 70, 60, 200],
    ],
    dtype=float,
)
# mean_actions = [100, 45, 70, 60, 200]
# action_forgetting (min over rows 1..4):
#   task 1: 100 - min(50, 90, 70, 120) = 50;  task 2: 45 - min(170, 40, 60, 35) = 10
#   task 3: 70 - min(200, 190, 30, 55) = 40;  task 4: 60 - min(150, 140, 140, 80) = -20
#   -> (50 + 10 + 40 - 20) / 4 = 80 / 4 = 20
A5_PI = np.array([150.0, 90.0, 140.0, 120.0, 200.0])
# action ratio = mean(100,45,70,60,200) / mean(150,90,140,120,200) = (475/5) / (700/5) = 95/140 = 0.678571


@pytest.mark.parametrize(
    "R, expected",
    [
        (R3, {"acc": 2.2 / 3, "bwt": -0.25, "fwt": 0.575, "forgetting": 0.275}),
        (R5, {"acc": 0.44, "bwt": -0.15, "fwt": 0.075, "forgetting": 0.175}),
    ],
    ids=["3 tasks", "5 tasks"],
)
def test_success_metrics_hand_computed(R, expected):
    assert acc(R) == approx(expected["acc"])
    assert bwt(R) == approx(expected["bwt"])
    assert fwt(R) == approx(expected["fwt"])
    assert forgetting(R) == approx(expected["forgetting"])


def test_bwt_fwt_divide_by_t_minus_1_not_t_as_the_gem_code():
    T = R5.shape[1]
    # the GEM code's BWT would be -0.6 / 5 = -0.12; ours is -0.6 / 4
    assert bwt(R5) * (T - 1) / T == approx(-0.12)
    assert bwt(R5) != approx(-0.12)


def test_avalanche_forgetting_variant_is_minus_bwt_and_differs_from_max():
    # Avalanche: mean_j (R[j,j] - R[T,j]); R5: (0.3 + 0.0 + 0.4 - 0.1) / 4 = 0.15 = -BWT
    T = R5.shape[1]
    avalanche = np.mean([R5[j + 1, j] - R5[T, j] for j in range(T - 1)])
    assert avalanche == approx(-bwt(R5)) == approx(0.15)
    assert forgetting(R5) == approx(0.175)  # the max variant sees task 2's later peak


@pytest.mark.parametrize(
    "A, A_pi, actions, act_forg, ratio",
    [
        (A3, A3_PI, [80, 50, 20], 30.0, 0.5),
        (A5, A5_PI, [100, 45, 70, 60, 200], 20.0, 95 / 140),
    ],
    ids=["3 tasks", "5 tasks"],
)
def test_action_metrics_hand_computed(A, A_pi, actions, act_forg, ratio):
    np.testing.assert_allclose(mean_actions(A), actions)
    assert action_forgetting(A) == approx(act_forg)
    assert action_ratio(A[-1], A_pi) == approx(ratio)


def test_action_ratio_paper_table_2():
    # Paper Table 2, LLfTC / RRT: 4/10, 200/200, 50/134, 51/99, 200/200.
    llftc = np.array([4, 200, 50, 51, 200.0])
    rrt = np.array([10, 200, 134, 99, 200.0])
    # all tasks: (4+200+50+51+200) / (10+200+134+99+200) = 505 / 643
    assert action_ratio(llftc, rrt) == approx(505 / 643)
    # tasks 1, 3, 4 (both solve): (4+50+51) / (10+134+99) = 105 / 243 = 0.432 -> "more than 2x fewer"
    solved = [0, 2, 3]
    assert action_ratio(llftc[solved], rrt[solved]) == approx(105 / 243)
    # ratio of means, not mean of ratios: (0.4 + 1 + 0.373 + 0.515 + 1) / 5 = 0.658
    assert action_ratio(llftc, rrt) != approx(np.mean(llftc / rrt), abs=1e-3)


def test_all_metrics_keys_and_values():
    A_pi_matrix = np.vstack([A3[1:], A3_PI])  # a (T+1, T) pi matrix: its final row is used
    m = all_metrics(R3, A3, A_pi=A_pi_matrix)
    assert (
        tuple(m)
        == METRIC_KEYS
        == (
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
    )
    assert m["acc"] == approx(2.2 / 3)
    assert m["bwt"] == approx(-0.25)
    assert m["plasticity"] == approx((0.8 + 0.9 + 1.0) / 3)  # the diagonal R[1,1], R[2,2], R[3,3]
    assert m["fwt"] == approx(0.575)
    assert m["forgetting"] == approx(0.275)
    assert m["mean_actions"] == approx([80, 50, 20])
    assert m["action_forgetting"] == approx(30.0)
    assert m["action_ratio_vs_pi"] == approx(0.5)
    assert m["task_just_trained"] == approx([0.8, 0.9, 1.0]) and m["task_final"] == approx(list(R3[-1]))
    # a final row works as A_pi too, and JSON-ready python types come back
    m_row = all_metrics(R5, A5, A_pi=A5_PI)
    assert m_row["action_ratio_vs_pi"] == approx(95 / 140)
    lists = ("mean_actions", "task_just_trained", "task_final")
    assert all(type(v) is float for k, v in m_row.items() if k not in lists)
    assert all(type(v) is float for k in lists for v in m_row[k])


def test_all_metrics_without_pi_gives_nan_ratio():
    assert math.isnan(all_metrics(R3, A3)["action_ratio_vs_pi"])


# ----------------------------------------------------------------------------- edge cases


def test_one_task_undefined_metrics_are_nan():
    R = np.array([[0.2], [0.7]])
    A = np.array([[200.0], [30.0]])
    assert acc(R) == approx(0.7)
    for f in (bwt, fwt, forgetting):
        assert math.isnan(f(R))
    assert math.isnan(action_forgetting(A))
    m = all_metrics(R, A, A_pi=[60.0])
    assert m["acc"] == approx(0.7)
    assert math.isnan(m["bwt"]) and math.isnan(m["fwt"]) and math.isnan(m["forgetting"])
    assert m["mean_actions"] == [30.0]
    assert math.isnan(m["action_forgetting"])
    assert m["action_ratio_vs_pi"] == approx(0.5)  # 30 / 60


def test_all_zeros():
    R = np.zeros((4, 3))
    assert acc(R) == 0.0 and bwt(R) == 0.0 and fwt(R) == 0.0 and forgetting(R) == 0.0
    A = np.full((4, 3), 200.0)  # every episode failed: all at max_actions
    assert action_forgetting(A) == 0.0
    assert action_ratio(A[-1], A[-1]) == 1.0


def test_task_never_solved():
    # task 2 never solved (column of zeros, actions at max_actions 200)
    R = np.array([[0.2, 0.0, 0.1], [0.9, 0.0, 0.1], [0.7, 0.0, 0.5], [0.6, 0.0, 0.8]])
    # ACC = (0.6 + 0 + 0.8) / 3 = 0.466667
    # BWT = [(0.6-0.9) + (0-0)] / 2 = -0.15
    # FWT = [(R[1,2]-R[0,2]) + (R[2,3]-R[0,3])] / 2 = [(0-0) + (0.5-0.1)] / 2 = 0.2
    # forgetting = [(max(0.9, 0.7) - 0.6) + (max(0, 0) - 0)] / 2 = 0.15
    assert acc(R) == approx(1.4 / 3)
    assert bwt(R) == approx(-0.15)
    assert fwt(R) == approx(0.2)
    assert forgetting(R) == approx(0.15)
    A = np.array([[200, 200, 190], [30, 200, 180], [50, 200, 90], [60, 200, 40]], dtype=float)
    # action_forgetting = [(60 - min(30, 50)) + (200 - 200)] / 2 = 15
    assert action_forgetting(A) == approx(15.0)
    np.testing.assert_allclose(mean_actions(A), [60, 200, 40])


def test_perfect_learner_no_forgetting():
    # learns each task fully, keeps it: BWT = 0, forgetting = 0, ACC = 1
    R = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 1]], dtype=float)
    assert acc(R) == 1.0 and bwt(R) == 0.0 and forgetting(R) == 0.0 and fwt(R) == 0.0


# ----------------------------------------------------------------------------- validation


@pytest.mark.parametrize("f", [acc, bwt, fwt, forgetting])
def test_square_matrix_rejected_with_fix(f):
    with pytest.raises(ValueError, match=r"shape \(3, 3\); expected \(T\+1, T\) = \(4, 3\).*Fix"):
        f(np.zeros((3, 3)))


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros((2, 4)), np.zeros((1, 0)), np.zeros((2, 1, 1))])
def test_wrong_shapes_rejected(bad):
    with pytest.raises(ValueError, match="expected"):
        acc(bad)


def test_rate_out_of_range_named():
    R = R3.copy()
    R[2, 1] = 90.0  # a percentage
    with pytest.raises(ValueError, match=r"R\[2, 1\] = 90.0 is outside \[0, 1\].*Fix: divide"):
        acc(R)
    R[2, 1] = -0.1
    with pytest.raises(ValueError, match=r"R\[2, 1\] = -0.1"):
        bwt(R)


def test_nan_named():
    R = R3.copy()
    R[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"R\[1, 2\] = nan.*Fix"):
        forgetting(R)
    A = A3.copy()
    A[3, 0] = np.inf
    with pytest.raises(ValueError, match=r"A\[3, 0\] = inf"):
        mean_actions(A)


def test_action_validation():
    A = A3.copy()
    A[1, 1] = -5
    with pytest.raises(ValueError, match=r"A\[1, 1\] = -5.0 is negative"):
        action_forgetting(A)
    with pytest.raises(ValueError, match="3 tasks but A_pi_final_row has 2"):
        action_ratio([1, 2, 3], [1, 2])
    with pytest.raises(ValueError, match="mean 0"):
        action_ratio([1.0, 2.0], [0.0, 0.0])
    with pytest.raises(ValueError, match=r"A has shape \(6, 5\) but R has shape \(4, 3\)"):
        all_metrics(R3, A5)


def test_action_matrix_may_exceed_one_rates_may_not():
    assert action_forgetting(A3) == approx(30.0)  # 200 is fine for A
    with pytest.raises(ValueError, match="outside"):
        acc(A3)


# ----------------------------------------------------------------------------- cycles


def test_cycle_metrics_per_cycle():
    # Cycle 1 = R3; cycle 2 starts from cycle 1's final row and keeps everything learned.
    R_c2 = np.array([[0.5, 0.7, 1.0], [0.9, 0.7, 1.0], [0.9, 1.0, 1.0], [0.8, 1.0, 1.0]])
    # cycle 2: ACC = (0.8+1+1)/3 = 0.933333; BWT = [(0.8-0.9) + (1.0-1.0)] / 2 = -0.05
    #   FWT = [(R[1,2]-R[0,2]) + (R[2,3]-R[0,3])] / 2 = [(0.7-0.7) + (1.0-1.0)] / 2 = 0
    #   forgetting = [(max(0.9,0.9) - 0.8) + (max(0.7,1.0) - 1.0)] / 2 = 0.05
    out = cycle_metrics([R3, R_c2])
    assert [d["cycle"] for d in out] == [1, 2]
    assert out[0]["acc"] == approx(2.2 / 3) and out[0]["bwt"] == approx(-0.25)
    assert out[0]["fwt"] == approx(0.575) and out[0]["forgetting"] == approx(0.275)
    assert out[1]["acc"] == approx(2.8 / 3) and out[1]["bwt"] == approx(-0.05)
    assert out[1]["fwt"] == approx(0.0) and out[1]["forgetting"] == approx(0.05)
    assert set(out[0]) == {"cycle", "acc", "bwt", "plasticity", "fwt", "forgetting"}
    assert out[1]["plasticity"] == approx((0.9 + 1.0 + 1.0) / 3)  # cycle 2's diagonal


def test_cycle_metrics_with_actions():
    out = cycle_metrics([R3, R3], A_cycles=[A3, A3], A_pi=A3_PI)
    assert set(out[1]) == {"cycle", *METRIC_KEYS}
    assert out[1]["action_forgetting"] == approx(30.0) and out[1]["action_ratio_vs_pi"] == approx(0.5)


def test_cycle_metrics_validation_names_the_cycle():
    bad = R3.copy()
    bad[0, 0] = 2.0
    with pytest.raises(ValueError, match=r"R_cycles\[1\]\[0, 0\] = 2.0"):
        cycle_metrics([R3, bad])
    with pytest.raises(ValueError, match=r"R_cycles\[1\] has shape \(6, 5\) but R_cycles\[0\] has \(4, 3\)"):
        cycle_metrics([R3, R5])
    with pytest.raises(ValueError, match="single matrix"):
        cycle_metrics(R3)
    with pytest.raises(ValueError, match="A_cycles has 1"):
        cycle_metrics([R3, R3], A_cycles=[A3])


# ----------------------------------------------------------------------------- LIBERO

NAN = np.nan
# c[i, j, e]: success on task j at checkpoint e (e = 0, mid, end) of training task i. K = 3, E = 3.
C = np.array(
    [
        # stage 0: task 0's curve [0.0, 0.6, 0.4] peaks first at e* = 1; later tasks unmeasured
        [[0.0, 0.6, 0.4], [NAN, NAN, NAN], [NAN, NAN, NAN]],
        # stage 1: task 1's curve [0.2, 0.8, 0.8] peaks first at e* = 1 -> c_{1,0} = c[1,0,1] = 0.5
        [[0.6, 0.5, 0.1], [0.2, 0.8, 0.8], [NAN, NAN, NAN]],
        # stage 2: task 2's curve [0.1, 0.3, 0.9] peaks at e* = 2 -> c_{2,0} = 0.3, c_{2,1} = 0.4
        [[0.5, 0.4, 0.3], [0.8, 0.7, 0.4], [0.1, 0.3, 0.9]],
    ]
)
# frozen curves: [0.0, 0.6, 0.6], [0.2, 0.8, 0.8], [0.1, 0.3, 0.9]
# FWT_k = 1.2/3 = 0.4, 1.8/3 = 0.6, 1.3/3 = 0.433333; FWT = (0.4 + 0.6 + 0.433333) / 3 = 0.477778
#   (unfrozen, task 0 would give 1.0/3: FWT = 0.444444)
# NBT_0 = [(0.6 - 0.5) + (0.6 - 0.3)] / 2 = 0.2; NBT_1 = (0.8 - 0.4) / 1 = 0.4; NBT = (0.2 + 0.4) / 2 = 0.3
#   (last-argmax e* = 2 for stage 1 would use c[1,0,2] = 0.1: NBT_0 = 0.4)
# AUC_0 = (0.4 + 0.5 + 0.3) / 3 = 0.4; AUC_1 = (0.6 + 0.4) / 2 = 0.5; AUC_2 = 0.433333 / 1
#   AUC = (0.4 + 0.5 + 0.433333) / 3 = 0.444444


def test_libero_hand_computed():
    assert libero_fwt(C) == approx(1.433333333 / 3)
    assert nbt(C) == approx(0.3)
    assert auc(C) == approx(1.333333333 / 3)


def test_libero_single_task():
    c = np.array([[[0.0, 0.5, 0.25]]])  # frozen [0, 0.5, 0.5] -> FWT = AUC = 1/3
    assert libero_fwt(c) == approx(1 / 3)
    assert auc(c) == approx(1 / 3)
    assert math.isnan(nbt(c))


def test_libero_validation():
    with pytest.raises(ValueError, match=r"shape \(3, 2, 3\); expected \(K, K, E\)"):
        nbt(np.zeros((3, 2, 3)))
    c = C.copy()
    c[1, 1, 0] = NAN
    with pytest.raises(ValueError, match=r"c\[1, 1, 0\] = nan"):
        libero_fwt(c)
    c = C.copy()
    c[2, 1, 2] = NAN  # the entry NBT needs: task 1 at stage 2's e* = 2
    with pytest.raises(ValueError, match=r"c\[2, 1, 2\] = nan.*e\* = 2"):
        nbt(c)
    c = C.copy()
    c[2, 1, 0] = NAN  # not read: task 1 at a checkpoint stage 2 does not keep
    assert nbt(c) == approx(0.3)


# ----------------------------------------------------------------------------- Wilson


def _wilson_closed_form(k, n, z):
    # Algebraically rearranged form, typed separately: (2k + z^2 +- z sqrt(z^2 + 4k(n-k)/n)) / (2(n + z^2))
    root = z * math.sqrt(z * z + 4 * k * (n - k) / n)
    return ((2 * k + z * z - root) / (2 * (n + z * z)), (2 * k + z * z + root) / (2 * (n + z * z)))


@pytest.mark.parametrize(
    "k, n, low, high",
    [
        (8, 10, 0.4902, 0.9433),
        # Newcombe (1998), Stat. Med. 17:857, Table II, method 3 (score, no continuity correction)
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_published_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == approx(low, abs=5e-5) and hi == approx(high, abs=5e-5)


@pytest.mark.parametrize("k, n", [(0, 1), (1, 1), (3, 7), (8, 10), (50, 200), (199, 200)])
@pytest.mark.parametrize("z", [1.0, 1.645, 1.96, 2.576])
def test_wilson_against_independent_forms(k, n, z):
    lo, hi = wilson_interval(k, n, z=z)
    ref = _wilson_closed_form(k, n, z)
    assert (lo, hi) == approx(ref, abs=1e-12)
    if z == 1.96:  # scipy's implementation at its 95% level
        ci = scipy.stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert (lo, hi) == approx((ci.low, ci.high), abs=1e-4)


def test_wilson_edge_cases():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(0, 5)
    assert lo == 0.0 and 0 < hi < 1
    lo, hi = wilson_interval(5, 5)
    assert hi == 1.0 and 0 < lo < 1
    for bad in [(6, 5), (-1, 5), (1, -1), (0.5, 2.5)]:
        with pytest.raises(ValueError, match="expected"):
            wilson_interval(*bad)
    with pytest.raises(ValueError, match="z = 0"):
        wilson_interval(1, 2, z=0)


# ----------------------------------------------------------------------------- bootstrap


def test_bootstrap_degenerate():
    assert bootstrap_interval([0.7]) == (0.7, 0.7)
    assert bootstrap_interval([0.3, 0.3, 0.3]) == (0.3, 0.3)


def test_bootstrap_two_values_derived():
    # Resample means of [0, 1] (n = 2): 0 w.p. 1/4, 0.5 w.p. 1/2, 1 w.p. 1/4.
    # 90%: the 5% quantile lies in the mass at 0, the 95% in the mass at 1 -> (0, 1).
    # 40%: the 30% and 70% quantiles both lie in the mass at 0.5 (CDF 0.25 .. 0.75) -> (0.5, 0.5).
    # (4000 draws put the empirical CDF within ~0.007 of 0.25 and 0.75: far from 0.3 and 0.7.)
    assert bootstrap_interval([0.0, 1.0]) == (0.0, 1.0)
    assert bootstrap_interval([0.0, 1.0], confidence=0.4) == (0.5, 0.5)


def test_bootstrap_against_exact_enumeration_and_scipy():
    x = np.array([0.12, 0.35, 0.41, 0.77, 0.9])
    lo, hi = bootstrap_interval(x, n_resamples=20000)
    # exact bootstrap distribution: all 5^5 equally likely resamples
    means = np.array([x[list(i)].mean() for i in itertools.product(range(5), repeat=5)])
    exact = np.quantile(means, [0.05, 0.95])
    assert (lo, hi) == approx(tuple(exact), abs=0.01)
    ref = scipy.stats.bootstrap(
        (x,), np.mean, n_resamples=20000, confidence_level=0.9, method="percentile", rng=np.random.default_rng(1)
    ).confidence_interval
    assert (lo, hi) == approx((ref.low, ref.high), abs=0.01)
    assert lo < x.mean() < hi


def test_bootstrap_deterministic_given_seed():
    x = [0.12, 0.35, 0.41, 0.77, 0.9]
    assert bootstrap_interval(x, seed=3) == bootstrap_interval(x, seed=3)
    assert bootstrap_interval(x, seed=3) != bootstrap_interval(x, seed=4)
    # wider level, wider interval
    lo90, hi90 = bootstrap_interval(x)
    lo50, hi50 = bootstrap_interval(x, confidence=0.5)
    assert lo90 <= lo50 < hi50 <= hi90


def test_bootstrap_validation():
    with pytest.raises(ValueError, match=r"values\[1\] = nan"):
        bootstrap_interval([0.1, float("nan")])
    with pytest.raises(ValueError, match="non-empty"):
        bootstrap_interval([])
    with pytest.raises(ValueError, match="confidence = 1.5"):
        bootstrap_interval([0.1, 0.2], confidence=1.5)
    with pytest.raises(ValueError, match="n_resamples = 0"):
        bootstrap_interval([0.1, 0.2], n_resamples=0)
