"""Episode bookkeeping: loop erasure of a completed episode's pairs."""
from __future__ import annotations

from llftc_bench.agents.episodes import erase_loops


def pair(name: str, key) -> tuple:
    return (name, 0, -1, 0.0, key)


def test_erase_loops_drops_detours_back_to_a_pose():
    # poses A -> B -> C -> B -> D: the detour B -> C -> B is dropped, so the path acts from A, B, D
    pairs = [pair("a1", "A"), pair("b1", "B"), pair("c1", "C"), pair("b2", "B"), pair("d1", "D")]
    assert [p[0] for p in erase_loops(pairs)] == ["a1", "b2", "d1"]


def test_erase_loops_nested_and_back_to_start():
    # A B A C D C E: first loop A..A erased (keeps the last action from A), then C..C
    pairs = [pair(n, k) for n, k in [("a1", "A"), ("b1", "B"), ("a2", "A"), ("c1", "C"), ("d1", "D"),
                                      ("c2", "C"), ("e1", "E")]]
    assert [p[0] for p in erase_loops(pairs)] == ["a2", "c2", "e1"]
    assert erase_loops([]) == []
    no_loop = [pair("x", 1), pair("y", 2)]
    assert erase_loops(no_loop) == no_loop


def test_cycle_matrices_chain_the_passes():
    from llftc_bench.protocol.trainer import cycle_matrices

    # T = 2, 3 passes; pass 1 = rows 0..2, pass 2 starts from pass 1's last row, pass 3 from pass 2's
    m = {"success": [[0, 0], [1, 0], [1, 1]], "actions": [[9, 9], [5, 9], [5, 4]],
         "c1.1": {"success": [0, 1], "actions": [9, 4]}, "c1.2": {"success": [1, 1], "actions": [3, 3]},
         "c2.1": {"success": [1, 0], "actions": [2, 9]}, "c2.2": {"success": [1, 1], "actions": [2, 2]}}
    out = cycle_matrices({"pi_theta": m}, 2, 3)["pi_theta"]
    assert out["success"] == [[[0, 0], [1, 0], [1, 1]], [[1, 1], [0, 1], [1, 1]], [[1, 1], [1, 0], [1, 1]]]
    assert out["actions"][2] == [[3, 3], [2, 9], [2, 2]]
    assert cycle_matrices({"p": {"success": [[0]], "actions": [[1]]}}, 1, 3) == {}  # not tested every pass
