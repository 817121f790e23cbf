"""The paper's claims (llftc_bench/evaluation/claims.py): on hand-made episodes whose answers
are worked out by hand, and on the committed paper leaderboard against a recomputation from
its result files written here with plain json and arithmetic."""
from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from pathlib import Path
from types import SimpleNamespace

import pytest

from llftc_bench.evaluation.claims import CLAIMS, Claim, budget_of, executed, measure, verdict
from llftc_bench.evaluation.statistics import Interval
from llftc_bench.protocol.results import EpisodeRecord
from llftc_bench.protocol.schedule import TestRow

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "leaderboards" / "paper"
PAPER_LEARNS = REPO / "leaderboards" / "paper_learns"
BUDGET = 200


def ep(policy: str, row: str, task: int, seed: int, success: bool, actions: int, failed: int) -> EpisodeRecord:
    return EpisodeRecord(task=task, scene=f"s{task}", phase="test", policy=policy, seed=seed, success=success,
                         actions=actions, failed_actions=failed, row=TestRow.from_key(row))


def run(p21: tuple[bool, int, int] = (True, 16, 4)) -> SimpleNamespace:
    """Two tasks, two test episodes each; LLfTC's last row is row 2 (after task 2).
    ``p21``: pi alone's (success, actions, failed) on task 1, seed 21."""
    eps = [  # in schedule order: row 0, row 1, row 2
        # row 0: pi on task 0 executes 25, then fails; on task 1 40 and (16 - 4 =) 12 by default
        ep("pi", "0", 0, 10, True, 30, 5), ep("pi", "0", 0, 11, False, BUDGET, 7),
        ep("pi", "0", 1, 20, True, 40, 0), ep("pi", "0", 1, 21, *p21),
        # row 0: LLfTC before training completes 1 of 2 on task 0, 0 of 2 on task 1
        ep("llftc", "0", 0, 10, True, 50, 0), ep("llftc", "0", 0, 11, False, BUDGET, 1),
        ep("llftc", "0", 1, 20, False, BUDGET, 0), ep("llftc", "0", 1, 21, False, BUDGET, 0),
        # an earlier LLfTC row and a pi_theta test: not read by the claims
        ep("llftc", "1", 0, 10, False, BUDGET, 0), ep("pi_theta", "2", 0, 10, False, BUDGET, 0),
        # row 2, LLfTC after all training: task 0 executes 10 and 20; task 1 fails, then executes 8
        ep("llftc", "2", 0, 10, True, 12, 2), ep("llftc", "2", 0, 11, True, 20, 0),
        ep("llftc", "2", 1, 20, False, BUDGET, 3), ep("llftc", "2", 1, 21, True, 8, 0),
    ]
    return SimpleNamespace(episodes=eps, meta=SimpleNamespace(task_order=["s0", "s1"],
                                                              config={"env": {"max_actions": BUDGET}, "eval": {}}))


def test_one_run_counts_tasks_and_divides_executed_actions_by_hand():
    got = measure([run()], n_resamples=200)
    # completed: LLfTC 2/2 and 1/2 -> 2; pi 1/2 and 2/2 -> 2; row 0: 1/2 and 0/2 -> 1
    assert got["llftc_tasks_completed"].value == 2.0
    assert got["pi_tasks_completed"].value == 2.0
    assert got["llftc_row0_tasks_completed"].value == 1.0
    assert got["llftc_minus_pi_tasks_completed"].value == 0.0
    # both complete on (0, 10): 10 vs 25, and (1, 21): 8 vs 12
    assert got["llftc_pi_actions_both_completed"].value == pytest.approx(18 / 37)
    # all pairs, a failure at the budget: 10 + 20 + 200 + 8 against 25 + 200 + 40 + 12
    assert got["llftc_pi_actions_all"].value == pytest.approx(238 / 277)
    assert all(iv.seeds == 1 and iv.episodes == 2 and iv.low <= iv.high for iv in got.values())


def test_runs_are_averaged_as_per_run_ratios_not_pooled():
    # second run: pi executes 52 on (1, 21): its ratio is 18 / 77
    got = measure([run(), run(p21=(True, 52, 0))], n_resamples=200)
    assert got["llftc_pi_actions_both_completed"].value == pytest.approx((18 / 37 + 18 / 77) / 2)
    assert got["llftc_pi_actions_both_completed"].value != pytest.approx(36 / 114)  # the pooled ratio
    assert got["llftc_pi_actions_all"].value == pytest.approx((238 / 277 + 238 / 317) / 2)
    assert got["llftc_tasks_completed"].seeds == 2


def test_identical_policies_give_a_ratio_of_one_and_a_difference_of_zero():
    r = run()
    r.episodes = [e for e in r.episodes if e.policy != "pi"]
    r.episodes += [ep("pi", "0", e.task, e.seed, e.success, e.actions, e.failed_actions)
                   for e in r.episodes if e.policy == "llftc" and e.row.key == "2"]
    got = measure([r, r], n_resamples=200)
    for key in ("llftc_pi_actions_both_completed", "llftc_pi_actions_all"):
        assert (got[key].value, got[key].low, got[key].high) == (1.0, 1.0, 1.0)
    d = got["llftc_minus_pi_tasks_completed"]
    assert (d.value, d.low, d.high) == (0.0, 0.0, 0.0)


def test_a_run_without_llftc_or_pi_tests_has_no_claims():
    r = run()
    r.episodes = [e for e in r.episodes if e.policy != "pi"]
    assert measure([r]) == {} and measure([]) == {}


def test_executed_actions_and_the_budget_name_what_is_missing():
    assert executed(ep("pi", "0", 0, 1, True, 30, 5)) == 25
    with pytest.raises(ValueError, match="failed_actions=None"):
        executed(ep("pi", "0", 0, 1, True, 30, None))
    assert budget_of({"env": {"max_actions": 200}, "eval": {"max_actions": None}}) == 200
    assert budget_of({"env": {"max_actions": 200}, "eval": {"max_actions": 7}}) == 7
    with pytest.raises(ValueError, match="expected the test budget"):
        budget_of({"env": {}})


def test_verdict_reads_the_interval_against_the_papers_value_on_its_side():
    at_least = Claim("k", "tasks", "3 of 5", 3.0, True)
    below = Claim("k", "ratio", "0.43", 0.43, False)
    iv = lambda lo, hi: Interval((lo + hi) / 2, lo, hi, 10, 10)  # noqa: E731
    assert [verdict(iv(3.0, 4.0), at_least), verdict(iv(1.0, 2.9), at_least), verdict(iv(2.5, 3.5), at_least)] == [
        "reproduced", "not reproduced", "not told apart"]
    assert [verdict(iv(0.2, 0.42), below), verdict(iv(0.43, 1.2), below), verdict(iv(0.3, 0.6), below)] == [
        "reproduced", "not reproduced", "not told apart"]
    assert verdict(None, below) == "not measured"
    assert verdict(Interval(1.0, math.nan, math.nan, 10, 10), below) == "not measured"
    values = {c.key: c.value for c in CLAIMS}
    assert values["llftc_pi_actions_both_completed"] == pytest.approx((4 + 50 + 51) / (10 + 134 + 99))
    assert values["llftc_pi_actions_all"] == pytest.approx((4 + 200 + 50 + 51 + 200) / (10 + 200 + 134 + 99 + 200))


# ----------------------------------------------------------------------------- the committed leaderboard


def recomputed(files: list[Path]) -> tuple[float, float]:
    """(mean over runs of LLfTC/pi executed actions where both complete, mean pi tasks completed),
    from the files' JSON alone."""
    ratios, pi_completed = [], []
    for f in files:
        d = json.loads(f.read_text())
        tests = [e for e in d["episodes"] if e["phase"] == "test"]
        last = [e["after_task"] for e in tests if e["policy"] == "llftc"][-1]
        llftc = {(e["task"], e["seed"]): e for e in tests if e["policy"] == "llftc" and e["after_task"] == last}
        pi = {(e["task"], e["seed"]): e for e in tests if e["policy"] == "pi" and e["after_task"] == "0"}
        assert set(llftc) == set(pi) and len(pi) == len(d["task_order"]) * d["test_episodes"]
        both = [k for k in pi if llftc[k]["success"] and pi[k]["success"]]
        num = sum(llftc[k]["actions"] - llftc[k]["failed_actions"] for k in both)
        den = sum(pi[k]["actions"] - pi[k]["failed_actions"] for k in both)
        ratios.append(num / den)
        per_task = defaultdict(list)
        for (task, _), e in pi.items():
            per_task[task].append(1.0 if e["success"] else 0.0)
        pi_completed.append(sum(1 for v in per_task.values() if sum(v) / len(v) >= 0.5))
    return sum(ratios) / len(ratios), sum(pi_completed) / len(pi_completed)


@pytest.mark.parametrize("board, min_runs", [(PAPER, 10), (PAPER_LEARNS, 8)], ids=["paper", "paper_learns"])
def test_committed_paper_columns_equal_a_recomputation_from_the_result_files(board, min_runs):
    with (board / "results.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh) if r["llftc_pi_actions_both_completed_mean"]]
    assert len(rows) == 8  # every learning method; pi_only and random test no LLfTC
    runs: dict[tuple[str, str, str], list[Path]] = defaultdict(list)
    for f in sorted((board / "runs").glob("*/results.json")):
        d = json.loads(f.read_text())
        if d["status"] == "finished":
            runs[(d["method"], d["config_hash"], d["git_commit"])].append(f)
    for r in rows:
        files = runs[(r["method"], r["config_hash"], r["git_commit"])]
        assert len(files) == int(r["seeds"]) >= min_runs, r["method"]
        ratio, pi_done = recomputed(files)
        assert float(r["llftc_pi_actions_both_completed_mean"]) == pytest.approx(ratio, rel=1e-12), r["method"]
        assert float(r["pi_tasks_completed_mean"]) == pytest.approx(pi_done, rel=1e-12), r["method"]
        lo, hi = float(r["llftc_pi_actions_both_completed_low"]), float(r["llftc_pi_actions_both_completed_high"])
        assert 0.0 < lo <= ratio <= hi < 3.0
        lo, hi = float(r["pi_tasks_completed_low"]), float(r["pi_tasks_completed_high"])
        assert 0.0 <= lo <= hi <= 5.0 and hi - lo < 2.0
