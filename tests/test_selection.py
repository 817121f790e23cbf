"""The buffer's selection rules (b, b_balanced, reservoir, ring), buffer_stats, and the budget's config.

Hand examples use the seven entries of tests/test_buffer.py: task 0 has B = 0.5, -1.0, inf
(seq 0, 1, 2), task 1 has B = 2.0, -0.2, 0.0, 0.5 (seq 3 .. 6).
"""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.llftc.selection import SELECTIONS, reservoir_tags, stratified_sizes
from tests.test_buffer import rows

REPO = Path(__file__).resolve().parents[1]


def seven(selection: str, capacity: int = 4, seed: int = 0) -> SharedBuffer:
    buf = SharedBuffer(capacity=capacity, feature_dim=2, headroom=8, num_tasks=2, selection=selection, seed=seed)
    buf.extend(rows([0.5, -1.0, math.inf], 0, start=0))
    buf.extend(rows([2.0, -0.2, 0.0, 0.5], 1, start=10))
    buf.shrink()
    return buf


def test_rule_names():
    assert list(SELECTIONS) == ["b", "b_balanced", "reservoir", "ring"]


def test_b_keeps_the_lowest_B_over_all_tasks_hand_example():
    # -1.0 (1), -0.2 (4), 0.0 (5), then 0.5 ties seq 0 and 6: the newer (6) is kept
    assert seven("b").entries()["seq"].tolist() == [1, 4, 5, 6]


def test_b_balanced_ranks_within_equal_quotas_hand_example():
    # quotas [2, 2]: task 0 its two lowest (-1.0 seq 1, 0.5 seq 0), task 1 its two lowest (-0.2 seq 4, 0.0 seq 5)
    buf = seven("b_balanced")
    assert buf.entries()["seq"].tolist() == [0, 1, 4, 5]
    assert buf.stats() == {"offered": [3, 4], "kept": [2, 2]}


def test_ring_keeps_each_tasks_newest_hand_example():
    # quotas [2, 2]: task 0 seq 2, 1 (the inf entry too: ring ignores B), task 1 seq 6, 5
    assert seven("ring").entries()["seq"].tolist() == [1, 2, 5, 6]


def test_balanced_quota_gives_a_small_tasks_share_to_the_others():
    # capacity 5: task 0 offers 1 entry, task 1 offers 6 -> quotas [1, 4]
    buf = SharedBuffer(capacity=5, feature_dim=2, headroom=8, num_tasks=2, selection="b_balanced")
    buf.extend(rows([3.0], 0))                                   # seq 0
    buf.extend(rows([6.0, 5.0, 4.0, 3.0, 2.0, 1.0], 1, start=1))   # seq 1..6
    buf.shrink()
    assert buf.entries()["seq"].tolist() == [0, 3, 4, 5, 6]
    assert stratified_sizes([3, 3, 3], 4) == [2, 1, 1]


def splitmix_tag(seq: int, seed: int) -> float:
    """An independent SplitMix64 in Python integers (the reference of reservoir_tags)."""
    m = 2**64 - 1
    z = ((seq + (seed % 2**32) * 2**32 + 1) * 0x9E3779B97F4A7C15) & m
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & m
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & m
    z ^= z >> 31
    return (z >> 11) / 2**53


def test_reservoir_keeps_the_smallest_tags():
    for seed in (0, 3):
        tags = reservoir_tags(torch.arange(7), seed).tolist()
        assert tags == [splitmix_tag(s, seed) for s in range(7)]
        expected = sorted(sorted(range(7), key=lambda s: tags[s])[:4])
        assert seven("reservoir", seed=seed).entries()["seq"].tolist() == expected


def test_reservoir_does_not_depend_on_when_the_buffer_shrinks():
    """Bottom-k: shrinking after every episode or once at the end keeps the same pairs."""
    every = SharedBuffer(capacity=5, feature_dim=2, headroom=40, num_tasks=3, selection="reservoir", seed=7)
    once = SharedBuffer(capacity=5, feature_dim=2, headroom=40, num_tasks=3, selection="reservoir", seed=7)
    for t in range(3):
        for buf in (every, once):
            buf.extend(rows([float(i) for i in range(8)], t, start=10 * t))
        every.shrink()
    once.shrink()
    assert every.entries()["seq"].tolist() == once.entries()["seq"].tolist()
    assert every.stats() == once.stats() and sum(every.stats()["kept"]) == 5


def test_reservoir_is_a_uniform_sample_of_the_stream():
    """Each of 20 pairs offered in 4 episodes is kept with probability 5/20 (over 2000 seeds: 0.25 +- 0.04)."""
    kept = torch.zeros(20)
    for seed in range(2000):
        buf = SharedBuffer(capacity=5, feature_dim=2, headroom=10, num_tasks=1, selection="reservoir", seed=seed)
        for e in range(4):
            buf.extend(rows([0.0] * 5, 0, start=5 * e))
            buf.shrink()
        kept[buf.entries()["seq"]] += 1
    freq = kept / 2000
    assert freq.min() > 0.21 and freq.max() < 0.29, freq.tolist()


def test_per_task_applies_the_rule_within_each_task():
    # capacity 2 of each task, ring: task 0 keeps seq 1, 2; task 1 seq 5, 6
    buf = SharedBuffer(capacity=2, feature_dim=2, headroom=8, num_tasks=2, per_task=True, selection="ring")
    buf.extend(rows([0.5, -1.0, math.inf], 0))
    buf.extend(rows([2.0, -0.2, 0.0, 0.5], 1, start=10))
    buf.shrink()
    assert buf.entries()["seq"].tolist() == [1, 2, 5, 6]


def test_offered_survives_a_checkpoint_and_a_rule_mismatch_is_refused():
    buf = seven("b_balanced")
    again = SharedBuffer(capacity=4, feature_dim=2, headroom=8, num_tasks=2, selection="b_balanced")
    again.load_state_dict(buf.state_dict())
    assert again.stats() == {"offered": [3, 4], "kept": [2, 2]}
    other = SharedBuffer(capacity=4, feature_dim=2, headroom=8, num_tasks=2, selection="ring")
    with pytest.raises(ValueError, match="selection=b_balanced but this buffer has selection=ring"):
        other.load_state_dict(buf.state_dict())


def test_buffer_rejects_an_unknown_rule_and_a_too_small_balanced_budget():
    with pytest.raises(ValueError, match=r"buffer.selection='fifo': expected one of \['b', 'b_balanced', 'reservoir', 'ring'\]"):
        SharedBuffer(capacity=4, feature_dim=2, selection="fifo")
    with pytest.raises(ValueError, match="capacity must be at least 5"):
        SharedBuffer(capacity=3, feature_dim=2, num_tasks=5, selection="ring")
    SharedBuffer(capacity=3, feature_dim=2, num_tasks=5, selection="reservoir")   # no quotas: allowed


# ----------------------------------------------------------------------------- config


def problems(*flags: str) -> str:
    from llftc_bench.config import ConfigError, parse_cli

    with pytest.raises(ConfigError) as e:
        parse_cli(list(flags))
    return str(e.value)


def test_config_errors_name_the_value_the_rules_and_the_fix():
    text = problems("--suite", "budget", "--buffer.selection", "fifo")
    assert "buffer.selection = 'fifo'" in text and "['b', 'b_balanced', 'reservoir', 'ring']" in text
    assert "a positive number of entries" in problems("--suite", "budget", "--buffer.capacity", "0")
    text = problems("--suite", "budget", "--buffer.capacity", "4", "--buffer.selection", "b_balanced")
    assert "equal quotas over the 5 tasks" in text and "expected >= 5" in text
    assert "er.replay_batch = 0" in problems("--suite", "budget", "--er.replay-batch", "0")


def test_new_fields_at_their_default_keep_the_committed_config_hashes():
    """Every committed suite run's folder name (its config hash) is what its sweep file expands to
    now, but joint's: its one definition (an unbounded buffer in every suite) is a new config, so
    its planned names may differ from committed runs of the earlier definition, one for one."""
    from llftc_bench.experiments.sweep import expand, load_sweep

    for suite in ("goals", "paper"):
        names = {r.name for r in expand(load_sweep(REPO / "baselines" / f"{suite}.yaml"))}
        committed = {p.name for p in (REPO / "leaderboards" / suite / "runs").iterdir() if p.is_dir()}
        joint = {n for n in names | committed if n.startswith("joint-")}
        assert names - joint == committed - joint, sorted((names ^ committed) - joint)[:4]
        assert len(names & joint) == len(committed & joint) == 10


def test_budget_sweep_variants_expand_with_their_own_flags():
    from llftc_bench.config import parse_cli
    from llftc_bench.experiments.sweep import expand, load_sweep

    s = load_sweep(REPO / "baselines" / "budget.yaml")
    runs = expand(s)
    by = {}
    for r in runs:
        cfg = parse_cli(list(r.args))
        by.setdefault((r.method, cfg.buffer.capacity, cfg.buffer.per_task, cfg.buffer.selection), []).append(r)
    for m in ("finetune", "ewc", "agem", "er", "gem", "single"):
        assert len(by[(m, 300, False, "b")]) == 10
    for m in ("er", "gem"):
        assert len(by[(m, 300, False, "reservoir")]) == 10
    assert len(by[("joint", None, False, "b")]) == 10 and not any(k[0] == "joint" and k[1] is not None for k in by)
    assert len({r.name for r in runs}) == len(runs)
    # seed-major: every run of seed 0 (variants included) before any of seed 1
    seeds = [r.seed for r in runs]
    assert seeds == sorted(seeds, key=lambda x: (x not in s.seeds, s.seeds.index(x) if x in s.seeds else x))
