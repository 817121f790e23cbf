"""The test protocol on hand-made rows and episodes: the schedule's rows, per-cell samples,
the summary metrics from the last pass, the curve, LIBERO's metrics and the combined test."""
from __future__ import annotations

import math

import pytest

from llftc_bench.protocol.assemble import cell_sample, combined_vs_pi, curve, libero_curves, policy_metrics
from llftc_bench.protocol.plan import LEARNING
from llftc_bench.protocol.results import EpisodeRecord, PolicyResults
from llftc_bench.protocol.schedule import TestRow, TestStep, build_schedule
from llftc_bench.protocol.schedule import tested_rows as rows_of

approx = pytest.approx

# T = 2, 3 passes, tested with eval.pass_rows: rows 0..2, c1.2 (end of pass 2), c2.1, c2.2 (pass 3)
PASS_ROWS = {"success": [[0, 0], [1, 0], [1, 1]], "actions": [[9, 9], [5, 9], [5, 4]],
             "c1.2": {"success": [1, 1], "actions": [3, 3]},
             "c2.1": {"success": [0, 1], "actions": [9, 2]}, "c2.2": {"success": [1, 1], "actions": [2, 2]}}


def test_schedule_rows_per_pass_and_the_combined_test_at_the_ends():
    steps = build_schedule(2, "cyclic", 3, LEARNING, 2, every_cycle=False, pass_rows=True)
    rows = [r.key for r in rows_of(steps)]
    assert rows == ["0", "1", "2", "c1.2", "c2.1", "c2.2"]
    tests = [s for s in steps if isinstance(s, TestStep)]
    by = lambda p: sorted({s.row.key for s in tests if s.policy == p})  # noqa: E731
    assert by("pi_theta") == sorted(rows)
    assert by("llftc") == ["0", "c2.2"] and by("pi") == ["0"]
    # pi_theta 6 rows + llftc 2 rows + pi 1 row, x 2 tasks x 2 episodes
    assert len(tests) == (6 + 2 + 1) * 2 * 2
    old = build_schedule(2, "cyclic", 3, LEARNING, 1, every_cycle=False, pass_rows=False, side_rows="every")
    assert [r.key for r in rows_of(old)] == ["0", "1", "2", "final"]
    every = build_schedule(2, "cyclic", 3, LEARNING, 1, every_cycle=True)
    assert len(rows_of(every)) == 1 + 2 * 3
    # side_rows none: pi_theta alone, sequential rows 0, 1, 2 x 2 tasks x 3 episodes, and 2 x 4 training steps
    alone = build_schedule(2, "sequential", 4, LEARNING, 3, every_cycle=False, side_rows="none")
    assert {s.policy for s in alone if isinstance(s, TestStep)} == {"pi_theta"}
    assert sum(isinstance(s, TestStep) for s in alone) == 3 * 2 * 3 and len(alone) == 18 + 8


def test_cell_sample_is_the_wilson_interval():
    recs = [EpisodeRecord(0, "kitchen", "test", "pi_theta", i, i % 2 == 0, 5) for i in range(12)]
    s = cell_sample(recs)
    # Wilson, 6 of 12, z = 1.96: centre 0.5, half-width 1.96 / (1 + 3.8416/12) * sqrt(0.25/12 + 3.8416/576) = 0.2462
    assert (s["n"], s["successes"]) == (12, 6)
    assert s["wilson"] == approx([0.5 - 0.24622, 0.5 + 0.24622], abs=1e-4)


def test_summary_metrics_come_from_the_last_pass_with_the_series_kept():
    m = PolicyResults.from_json(PASS_ROWS)
    summary, series = policy_metrics(m, "cyclic", 3, 2, None)
    # pass 3: R = [[1, 1], [0, 1], [1, 1]] (row 0 = c1.2): ACC = 1, BWT = R[2,1] - R[1,1] = 1,
    # plasticity = (R[1,1] + R[2,2]) / 2 = 0.5, FWT = R[1,2] - R[0,2] = 0, forgetting = R[1,1] - R[2,1] = -1
    assert summary["pass"] == 3
    assert (summary["acc"], summary["bwt"], summary["plasticity"], summary["fwt"], summary["forgetting"]) == \
        approx((1.0, 1.0, 0.5, 0.0, -1.0))
    assert summary["mean_actions"] == approx([2, 2])
    # the first pass, kept: R = [[0, 0], [1, 0], [1, 1]]: BWT 0, plasticity 1, FWT 0
    f = summary["first_pass"]
    assert (f["acc"], f["bwt"], f["plasticity"], f["fwt"]) == approx((1.0, 0.0, 1.0, 0.0))
    assert [d["cycle"] for d in series] == [1, 3]  # pass 2 lacks c1.1: not in the series
    assert series[1]["plasticity"] == approx(0.5)
    # sequential (and one pass): rows 0..T
    seq, s2 = policy_metrics(PolicyResults.from_json({k: PASS_ROWS[k] for k in ("success", "actions")}),
                             "sequential", 3, 2, None)
    assert seq["pass"] == 1 and seq["bwt"] == approx(0.0) and s2 == []


def test_a_policy_of_the_ends_only_gets_the_last_row():
    m = PolicyResults.from_json({"success": [[0, 1], [None, None], [None, None]],
                                 "actions": [[9, 3], [None, None], [None, None]],
                                 "c2.2": {"success": [1, 0.5], "actions": [4, 8]},
                                 "final": {"success": [1, 0.5], "actions": [4, 8]}})
    out, series = policy_metrics(m, "cyclic", 3, 2, [10, 14])
    assert out["acc"] == approx(0.75) and out["action_ratio_vs_pi"] == approx(6 / 12) and series == []
    assert "bwt" not in out


def test_curve_and_libero():
    m = PolicyResults.from_json(PASS_ROWS)
    rows = [TestRow.from_key(k) for k in ("0", "1", "2", "c1.2", "c2.1", "c2.2")]
    assert [(p["row"], p["success"]) for p in curve(m, rows, 2, "cyclic")] == \
        [("0", [0, 0]), ("2", [1, 1]), ("c1.2", [1, 1]), ("c2.2", [1, 1])]
    assert "undefined" in libero_curves(m, 2, 3)  # pass 2 has no row after task 1
    full = dict(PASS_ROWS, **{"c1.1": {"success": [1, 0], "actions": [3, 9]}})
    out = libero_curves(PolicyResults.from_json(full), 2, 3)
    # c[tau, k, e]: task 0's own curve c[0, 0, :] = (R row 1, c1.1, c2.1)[0] = (1, 1, 0) -> best 1 at e* = 0,
    # frozen (1, 1, 1); task 1's c[1, 1, :] = (row 2, c1.2, c2.2)[1] = (1, 1, 1), e* = 0.
    # FWT = mean of the frozen curves = 1; NBT_0 = c_00 - c[1, 0, e*_1 = 0] = 1 - 1 = 0;
    # AUC_0 = (FWT_0 + c[1, 0, 0]) / 2 = 1, AUC_1 = FWT_1 = 1
    assert (out["fwt"], out["nbt"], out["auc"]) == approx((1.0, 0.0, 1.0))


def test_combined_test_is_a_paired_difference_on_the_same_seeds():
    last = TestRow.from_key("c2.2")
    eps = []
    for j in range(2):
        for i in range(4):
            seed = 100 + 10 * j + i
            eps.append(EpisodeRecord(j, "s", "test", "llftc", seed, True, 10, row=last))
            eps.append(EpisodeRecord(j, "s", "test", "pi", seed, i < 2, 30, row=TestRow.before_training()))
    out = combined_vs_pi(eps, last, 2, max_actions=50)
    # success: 1 - 0.5 on every task; actions: llftc 10, pi (30 + 30 + 50 + 50) / 4 = 40 -> -30
    assert out["success"]["difference"] == approx(0.5) and out["actions"]["difference"] == approx(-30.0)
    assert out["success"]["low"] <= 0.5 <= out["success"]["high"] and out["episodes"] == 4
    assert not math.isnan(out["actions"]["low"])
