"""SharedBuffer: B-ranked shrink across tasks, filtering, checkpoint round trip, input errors."""
from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import ENTRY_KEYS, SharedBuffer


def rows(B, task, feature_dim=2, epoch=0, episode=0, start=0.0):
    """Pairs whose features encode their position (start, start+1, ...) so entries can be identified."""
    n = len(B)
    tasks = task if isinstance(task, list) else [task] * n
    feats = torch.arange(start, start + n, dtype=torch.float32)[:, None].repeat(1, feature_dim)
    return TensorDict({
        "features": feats,
        "action": torch.arange(n) % 16,
        "object": torch.full((n,), -1),
        "B": torch.tensor(B, dtype=torch.float32),
        "task": torch.tensor(tasks),
        "epoch": torch.full((n,), epoch),
        "episode": torch.full((n,), episode),
    }, batch_size=[n])


def test_shrink_keeps_lowest_B_across_tasks_hand_example():
    buf = SharedBuffer(capacity=4, feature_dim=2, headroom=6)
    # task 0: B = 0.5, -1.0, inf ; task 1: B = 2.0, -0.2, 0.0, 0.5
    buf.extend(rows([0.5, -1.0, math.inf], 0, start=0))            # seq 0, 1, 2
    buf.extend(rows([2.0, -0.2, 0.0, 0.5], 1, start=10))           # seq 3, 4, 5, 6
    assert len(buf) == 7
    ejected = buf.shrink()
    assert ejected == 3
    # sorted: -1.0 (seq 1), -0.2 (seq 4), 0.0 (seq 5), 0.5 tie between seq 0 and seq 6 -> newest (6) kept
    kept = buf.entries()
    assert kept["seq"].tolist() == [1, 4, 5, 6]                    # stored back in insertion order
    assert kept["B"].tolist() == pytest.approx([-1.0, -0.2, 0.0, 0.5])
    assert kept["task"].tolist() == [0, 1, 1, 1]
    assert kept["features"][:, 0].tolist() == [1.0, 11.0, 12.0, 13.0]
    assert buf.tasks_present() == [0, 1]
    assert set(kept.keys()) == set(ENTRY_KEYS)


def test_per_task_shrink_keeps_capacity_of_each_task_hand_example():
    """The same 7 entries as above with per_task and capacity 2: task 0 keeps its two lowest
    (-1.0 seq 1, 0.5 seq 0), task 1 its two lowest (-0.2 seq 4, 0.0 seq 5); shared, the
    same capacity would keep -1.0 and -0.2 only."""
    buf = SharedBuffer(capacity=2, feature_dim=2, headroom=7, per_task=True, num_tasks=2)
    buf.extend(rows([0.5, -1.0, math.inf], 0, start=0))            # seq 0, 1, 2
    buf.extend(rows([2.0, -0.2, 0.0, 0.5], 1, start=10))           # seq 3, 4, 5, 6
    assert buf.shrink() == 3
    kept = buf.entries()
    assert kept["seq"].tolist() == [0, 1, 4, 5] and kept["task"].tolist() == [0, 0, 1, 1]
    assert kept["B"].tolist() == pytest.approx([0.5, -1.0, -0.2, 0.0])
    assert buf.shrink() == 0 and len(buf) == 4
    # room: 2 x 2 kept + 7 headroom; a third task id is refused
    with pytest.raises(ValueError, match=r"task ids \[2\]: expected ids below num_tasks=2"):
        buf.extend(rows([0.0], 2))
    # a checkpoint of another buffer kind is refused, one of this kind loads
    state = buf.state_dict()
    with pytest.raises(ValueError, match="per_task=True but this buffer has per_task=False"):
        SharedBuffer(capacity=2, feature_dim=2, headroom=7, num_tasks=2).load_state_dict(state)
    twin = SharedBuffer(capacity=2, feature_dim=2, headroom=7, per_task=True, num_tasks=2)
    twin.load_state_dict(state)
    assert twin.entries()["seq"].tolist() == [0, 1, 4, 5]


def test_shrink_ejects_inf_first_and_keeps_all_when_under_capacity():
    buf = SharedBuffer(capacity=3, feature_dim=2, headroom=2)
    buf.extend(rows([math.inf, 100.0, math.inf, -5.0], 0))
    assert buf.shrink() == 1
    assert sorted(buf.entries()["B"].tolist()) == [-5.0, 100.0, math.inf]
    assert buf.shrink() == 0 and len(buf) == 3
    buf.extend(rows([math.inf, 7.0], 2))
    buf.shrink()
    # of the two +inf entries (seq 2 old, seq 4 new) neither can beat 7.0: both gone
    assert buf.entries()["B"].tolist() == [100.0, -5.0, 7.0]
    assert buf.tasks_present() == [0, 2]


def test_entries_filter_by_task():
    buf = SharedBuffer(capacity=10, feature_dim=3, headroom=0)
    buf.extend(rows([0.0, 1.0, 2.0, 3.0], [0, 2, 0, 5], feature_dim=3))
    assert buf.entries(tasks=[0])["B"].tolist() == [0.0, 2.0]
    assert buf.entries(tasks=[2, 5])["task"].tolist() == [2, 5]
    assert buf.entries(tasks=5)["B"].tolist() == [3.0]
    assert len(buf.entries(tasks=[7])) == 0
    assert len(SharedBuffer(4, 3).entries()) == 0
    assert SharedBuffer(4, 3).tasks_present() == []


def test_state_dict_round_trip_preserves_entries_and_later_ranking(tmp_path):
    buf = SharedBuffer(capacity=3, feature_dim=2, headroom=4)
    buf.extend(rows([0.3, 0.1, 0.2, 0.9], 0))
    buf.shrink()
    path = tmp_path / "buf.pt"
    torch.save(buf.state_dict(), path)
    loaded = SharedBuffer(capacity=3, feature_dim=2, headroom=4)
    loaded.load_state_dict(torch.load(path, weights_only=True))
    assert (loaded.entries() == buf.entries()).all()
    # identical continuation on both; the tie 0.2 vs new 0.2 keeps the new one (seq must have survived)
    for b in (buf, loaded):
        b.extend(rows([0.2, 0.05, 5.0], 1, start=20))
        b.shrink()
    assert (loaded.entries() == buf.entries()).all()
    got = loaded.entries()
    assert got["B"].tolist() == pytest.approx([0.1, 0.2, 0.05])
    assert got["seq"].tolist() == [1, 4, 5]
    assert got["task"].tolist() == [0, 1, 1]


def test_unbounded_buffer_keeps_every_pair_past_its_first_storage_and_round_trips(tmp_path):
    buf = SharedBuffer(capacity=None, feature_dim=2, headroom=3, num_tasks=2, selection="b")
    # 4 episodes of 3 pairs (12 > the first storage of 3 + 3), with B that rule b would rank away
    for ep in range(4):
        buf.extend(rows([math.inf, 9.0, 1.0], ep % 2, episode=ep, start=10 * ep))
        assert buf.shrink() == 0
    got = buf.entries()
    assert got["seq"].tolist() == list(range(12))                      # every pair, in insertion order
    assert got["features"][:, 0].tolist() == [10 * e + i for e in range(4) for i in range(3)]
    assert buf.stats() == {"offered": [6, 6], "kept": [6, 6]}
    assert "capacity=unbounded" in repr(buf)
    path = tmp_path / "buf.pt"
    torch.save(buf.state_dict(), path)
    loaded = SharedBuffer(capacity=None, feature_dim=2, headroom=3, num_tasks=2)
    loaded.load_state_dict(torch.load(path, weights_only=True))
    assert (loaded.entries() == got).all()
    loaded.extend(rows([0.5] * 3, 1, start=100))
    assert loaded.entries()["seq"].tolist() == list(range(15))
    with pytest.raises(ValueError, match="checkpoint capacity=None but this buffer has capacity=300"):
        SharedBuffer(capacity=300, feature_dim=2, headroom=3, num_tasks=2).load_state_dict(buf.state_dict())


def test_load_rejects_mismatched_shape():
    buf = SharedBuffer(capacity=3, feature_dim=2)
    with pytest.raises(ValueError, match="feature_dim=2.*feature_dim=4"):
        SharedBuffer(capacity=3, feature_dim=4).load_state_dict(buf.state_dict())


@pytest.mark.parametrize("kwargs, match", [
    ({"capacity": -1, "feature_dim": 2}, r"capacity=-1: expected an int >= 1"),
    ({"capacity": 0, "feature_dim": 2}, r"capacity=0"),
    ({"capacity": 3, "feature_dim": 0}, r"feature_dim=0"),
    ({"capacity": 3, "feature_dim": 2, "headroom": -2}, r"headroom=-2"),
])
def test_bad_constructor_args(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SharedBuffer(**kwargs)


def test_bad_input_rows():
    buf = SharedBuffer(capacity=3, feature_dim=2, headroom=1)
    with pytest.raises(ValueError, match=r"features has shape \(2, 3\).*expected floating \(2, 2\)"):
        buf.extend(rows([0.0, 1.0], 0, feature_dim=3))
    with pytest.raises(ValueError, match="NaN"):
        buf.extend(rows([float("nan")], 0))
    bad = rows([0.0], 0)
    bad["action"] = bad["action"].float()
    with pytest.raises(ValueError, match="action has shape"):
        buf.extend(bad)
    with pytest.raises(ValueError, match="missing keys"):
        buf.extend(rows([0.0], 0).exclude("episode"))
    with pytest.raises(ValueError, match=r"exceed the kept entries \+ headroom = 3 \+ 1; call shrink"):
        buf.extend(rows([0.0] * 5, 0))
    assert len(buf) == 0


def test_rejects_non_finite_features():
    buf = SharedBuffer(capacity=3, feature_dim=2)
    bad = rows([0.0, 1.0], 0)
    bad["features"][1, 0] = float("inf")
    with pytest.raises(ValueError, match="1 row"):
        buf.extend(bad)
