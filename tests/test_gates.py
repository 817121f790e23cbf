"""Learnability gates (llftc_bench/analysis/gates.py) on hand-made leaderboard rows."""
from __future__ import annotations

import json

import numpy as np
import pytest

from llftc_bench.analysis.gates import GateDeclarationError, declared, evaluate, gate_lines, per_task_plasticity
from llftc_bench.evaluation.statistics import Interval
from llftc_bench.reports.leaderboard import Row
from llftc_bench.reports.suites import leaderboard_suites, suite_gates

ORDER_AB, ORDER_BA = json.dumps(["a", "b"]), json.dumps(["b", "a"])


def row(method: str, outcomes: np.ndarray, protocol: str = "sequential", keys=None, **kw) -> Row:
    S = outcomes.shape[0]
    kw.setdefault("stats", {})
    return Row(method=method, protocol=protocol, config_hash="h", git_commit="c", seeds=list(range(S)),
               task_orders=1, outcomes=outcomes, pairing=json.dumps([protocol, "c", {}]),
               seed_keys=keys or [f"{s}/{ORDER_AB}" for s in range(S)], **kw)


def filled(S: int, value: float, E: int = 4) -> np.ndarray:
    return np.full((S, 3, 2, E), value)


def gates_of(rows, suite="goals"):
    return {g.name: g for g in evaluate(rows, suite_gates(suite) if isinstance(suite, str) else suite)}


def test_each_suites_preset_declares_its_gates_and_their_kinds():
    assert leaderboard_suites() == ("paper", "paper_learns", "rooms", "goals", "long", "budget")
    kinds = {s: {g.name: g.gated for g in suite_gates(s).gates} for s in leaderboard_suites()}
    assert kinds["goals"] == {"single-task": True, "joint on top": True, "finetune forgets": True,
                              "GEM, ER beat finetune": True}
    assert kinds["rooms"] == {**kinds["goals"], "finetune forgets": False}
    assert kinds["paper"] == kinds["paper_learns"] == kinds["long"] == {**kinds["rooms"], "single-task": False}
    assert kinds["budget"] == {"single-task": False, "memory binds": True, "headroom": True,
                               "rehearsal told apart": True, "b vs reservoir": False, "finetune forgets": False,
                               "GEM, ER beat finetune": True}
    assert [s for s in leaderboard_suites() if suite_gates(s).claims] == ["paper", "paper_learns"]
    assert suite_gates("paper_learns").spec("single-task").threshold == 0.5   # its tuning's floor
    assert suite_gates("budget").capacity == 300 and suite_gates("goals").capacity is None
    assert suite_gates("budget").spec("headroom").threshold == 0.05


def test_a_declared_threshold_is_the_one_measured():
    half = declared("x", {"gates": {"single-task": {"kind": "gate", "min": 0.5}}})
    x = filled(2, 0.5)
    assert gates_of([row("single", x)], half)["single-task"].passed is True
    assert gates_of([row("single", x)], "goals")["single-task"].passed is False     # its 0.8
    assert "R[j, j] of single, >= 0.5 each" in gates_of([row("single", x)], half)["single-task"].detail
    only = gates_of([row("single", x), row("joint", filled(2, 1.0))], half)
    assert list(only) == ["single-task"]                                           # undeclared gates: not measured


@pytest.mark.parametrize("section, needle", [
    ({"gates": {"joint on tpo": {"kind": "gate"}}}, "unknown gate 'joint on tpo'; expected one of ['single-task'"),
    ({"gates": {"joint on top": {"kind": "gated"}}}, "expected a mapping with kind (gate or reported)"),
    ({"gates": {"joint on top": {"kind": "gate", "min": 1}}}, "expected a mapping with kind (gate or reported)"),
    ({"gates": {"single-task": {"kind": "gate", "min": "high"}}}, "single-task'].min = 'high': expected a number"),
    ({"gates": {"headroom": {"kind": "gate"}}}, "need a shared memory budget (buffer.per_task false"),
    ({"claims": "yes"}, "claims = 'yes': expected true or false"),
    ({"gate": {}}, "unknown key(s) ['gate']; expected gates, claims, position"),
    ([1], "expected a mapping with keys gates, claims"),
])
def test_a_bad_declaration_names_the_value_and_what_is_expected(section, needle):
    with pytest.raises(GateDeclarationError) as e:
        declared("x", section)
    assert needle in str(e.value) and "configs/suites/x.yaml, leaderboard" in str(e.value)


def test_per_task_plasticity_maps_each_order_back_to_its_tasks():
    x = np.zeros((2, 3, 2, 4))
    x[0, 1, 0] = [1, 1, 1, 0]   # order (a, b): a after a, 0.75
    x[0, 2, 1] = [1, 1, 1, 1]   # b after b, 1.0
    x[1, 1, 0] = [1, 0, 1, 1]   # order (b, a): b after b, 0.75
    x[1, 2, 1] = [0, 0, 1, 1]   # a after a, 0.5
    p = per_task_plasticity(row("single", x, keys=[f"0/{ORDER_AB}", f"1/{ORDER_BA}"]))
    assert p["a"].value == pytest.approx((0.75 + 0.5) / 2)
    assert p["b"].value == pytest.approx((1.0 + 0.75) / 2)
    assert p["a"].seeds == 2 and p["a"].episodes == 4


def test_single_task_gate_is_the_threshold_on_every_task():
    x = filled(2, 1.0)
    x[:, 2, 1, :2] = 0.0  # task b: 0.5 right after its training
    g = gates_of([row("single", x)])["single-task"]
    assert g.passed is False and g.gated and "b (sequential) 0.50" in g.detail
    assert gates_of([row("single", filled(2, 0.8, E=5))])["single-task"].passed is True
    assert gates_of([row("single", filled(2, 1.0))], suite="long")["single-task"].gated is False


def test_joint_on_top_uses_the_paired_difference_to_each_learning_method():
    up = gates_of([row("joint", filled(3, 1.0)), row("gem", filled(3, 0.0)), row("random", filled(3, 1.0))])
    assert up["joint on top"].passed is True and "joint - gem (sequential) 1.00 [1.00, 1.00]" in up["joint on top"].detail
    assert "random" not in up["joint on top"].detail  # a baseline is not a learning method
    down = gates_of([row("joint", filled(3, 0.0)), row("gem", filled(3, 1.0))])["joint on top"]
    assert down.passed is False and "-1.00" in down.detail
    assert gates_of([row("gem", filled(3, 1.0))])["joint on top"].passed is None


def test_finetune_forgets_and_methods_beat_finetune_read_the_intervals():
    forgets = row("finetune", filled(2, 0.5), theta={"bwt": Interval(-0.2, -0.3, -0.1, 5, 10)})
    holds = row("finetune", filled(2, 0.5), theta={"bwt": Interval(-0.2, -0.4, 0.05, 5, 10)})
    assert gates_of([forgets])["finetune forgets"].passed is True
    assert gates_of([holds])["finetune forgets"].passed is False
    assert gates_of([row("finetune", filled(2, 0.5), protocol="cyclic",
                         theta={"bwt": Interval(-0.2, -0.3, -0.1, 5, 10)})])["finetune forgets"].passed is None
    gem = row("gem", filled(2, 0.5), vs_finetune={"acc": Interval(0.1, 0.05, 0.2, 5, 10)})
    er = row("er", filled(2, 0.5), vs_finetune={"acc": Interval(0.1, -0.01, 0.2, 5, 10)})
    er_ok = row("er", filled(2, 0.5), vs_finetune={"acc": Interval(0.1, 0.01, 0.2, 5, 10)})
    assert gates_of([gem, er_ok])["GEM, ER beat finetune"].passed is True
    assert gates_of([gem, er])["GEM, ER beat finetune"].passed is False
    assert gates_of([gem])["GEM, ER beat finetune"].passed is None  # ER not measured


def test_gate_lines_are_a_table_with_one_line_per_gate():
    lines = gate_lines([row("single", filled(2, 1.0))], suite_gates("rooms"))
    table = [ln for ln in lines if ln.startswith("| ") and not ln.startswith("| gate |")]
    assert [ln.split(" | ")[0][2:] for ln in table] == ["single-task", "joint on top", "finetune forgets",
                                                        "GEM, ER beat finetune"]
    assert table[0].split(" | ")[1:3] == ["gate", "pass"] and table[2].split(" | ")[1:3] == ["reported", "not measured"]


def test_table2_counts_llftc_tasks_at_half_success_and_divides_its_actions_by_pi_alones():
    from types import SimpleNamespace

    from llftc_bench.analysis.table2 import table2
    from llftc_bench.protocol.results import PolicyResults
    from llftc_bench.protocol.schedule import TestRow

    def pol(success, actions):
        return PolicyResults([], [], later={TestRow.after_all_training(): (success, actions)})

    llftc = pol([0.5, 0.4, 1.0, 0.0], [40.0, 100.0, 20.0, 200.0])  # 0.5 counts, 0.4 does not: 2 of 4
    pi = pol([0.6, 0.6, 0.6, 0.6], [80.0, 120.0, 100.0, 200.0])
    got = table2(SimpleNamespace(policies={"llftc": llftc, "pi": pi}))
    assert got["completed"] == 2.0
    assert got["action_ratio"] == pytest.approx(360.0 / 500.0)
    no_pi = table2(SimpleNamespace(policies={"llftc": llftc}))
    assert no_pi["completed"] == 2.0 and np.isnan(no_pi["action_ratio"])
    assert all(np.isnan(v) for v in table2(SimpleNamespace(policies={"pi_theta": pi})).values())


def test_claim_lines_give_every_claim_of_every_row_with_its_verdict():
    from llftc_bench.analysis.gates import claim_lines
    from llftc_bench.evaluation.claims import CLAIMS

    ivs = {"llftc_tasks_completed": Interval(4.2, 3.3, 4.7, 10, 10),
           "llftc_pi_actions_both_completed": Interval(1.0, 0.82, 1.27, 10, 10),
           "llftc_pi_actions_all": Interval(0.9, 0.71, 1.11, 10, 10)}
    lines = claim_lines([row("gem", filled(2, 0.5), protocol="cyclic", claims=ivs),
                         row("random", filled(2, 0.5), protocol="cyclic")])
    table = [ln for ln in lines if ln.startswith("| gem")]
    assert len(table) == len(CLAIMS) and not any(ln.startswith("| random") for ln in lines)
    assert "| gem (cyclic) | tasks completed by LLfTC (Eq. 4), after all training | 3 of 5 (Table 2) | 10 | " \
           "4.20 [3.30, 4.70] | reproduced |" in table
    assert table[4].endswith("| 10 | 1.00 [0.82, 1.27] | not reproduced |")  # low 0.82 >= 0.43
    assert table[5].endswith("| 10 | 0.90 [0.71, 1.11] | not told apart |")  # holds 0.785
    assert table[1].endswith("| 0 | n/a | not measured |")  # a claim the row lacks
    absent = claim_lines([row("random", filled(2, 0.5))])
    assert sum(ln.endswith("| 0 | not measured | not measured |") for ln in absent) == len(CLAIMS)
    assert "## Claims" in gate_lines([], suite_gates("paper")) and "## Claims" not in gate_lines([], suite_gates("rooms"))


# ----------------------------------------------------------------------------- the budget suite's gates


def mem_row(method, value, capacity=300, per_task=False, selection="b", kept_offered=None, S=4):
    from llftc_bench.analysis.episode_stats import theta_stats
    from llftc_bench.analysis.leaderboard_rows import Memory

    x = filled(S, 0.0)
    x[:, :, :, : int(round(value * 4))] = 1.0   # every cell: value of its 4 test episodes succeed
    return row(method, x, memory=Memory(capacity, per_task, selection), theta=theta_stats(x),
               kept_offered=kept_offered if kept_offered is not None else [[0.2, 1.0]] * S)


def test_budget_gates_by_hand():
    rows = [mem_row("joint", 1.0, 2000, True, kept_offered=[[1.0, 1.0]] * 4),
            mem_row("gem", 0.75, kept_offered=[[0.3, 1.0], [0.45, 0.9], [0.1, 1.0], [0.2, 1.0]]),
            mem_row("er", 0.5), mem_row("agem", 0.5), mem_row("single", 1.0),
            mem_row("er", 0.25, selection="reservoir"), mem_row("gem", 0.5, capacity=1000)]
    g = gates_of(rows, "budget")
    assert "joint on top" not in g and g["memory binds"].gated and g["headroom"].gated
    # the largest past-task kept/offered of the bounded rows at 300 (joint and the 1000 row are not bounded at 300)
    assert g["memory binds"].passed is True and "gem (300 b) 0.45" in g["memory binds"].detail
    assert "1000" not in g["memory binds"].detail and "joint" not in g["memory binds"].detail
    # joint 1.0 - gem 0.75 (the best bounded learner; single is a reference): +0.25, its interval above 0
    assert g["headroom"].passed is True and "best bounded, gem (300 b, ACC 0.75): +0.25 [" in g["headroom"].detail
    t = g["rehearsal told apart"]
    assert t.passed is True and "gem - er +0.25 [" in t.detail and "er - agem +0.00 [+0.00, +0.00] ≈" in t.detail
    assert "er: b - reservoir +0.25 [" in g["b vs reservoir"].detail and not g["b vs reservoir"].gated
    assert "| b vs reservoir | reported | measured |" in "\n".join(gate_lines(rows, suite_gates("budget")))


def test_budget_gates_fail_where_memory_keeps_too_much_or_joint_has_no_headroom():
    rows = [mem_row("joint", 0.75, 2000, True), mem_row("gem", 0.75, kept_offered=[[0.6, 1.0]] * 4),
            mem_row("er", 0.75), mem_row("agem", 0.75)]
    g = gates_of(rows, "budget")
    assert g["memory binds"].passed is False and "gem (300 b) 0.60" in g["memory binds"].detail
    assert g["headroom"].passed is False and "+0.00 [+0.00, +0.00]" in g["headroom"].detail
    assert g["rehearsal told apart"].passed is False
    assert g["b vs reservoir"].passed is None
    assert gates_of(rows[1:], "budget")["headroom"].passed is None      # no joint row: not measured
