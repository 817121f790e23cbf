"""Replay in minibatches: ER's memory batch and GEM's per-task memory batch, against hand-built references."""
from __future__ import annotations

import copy

import pytest
import torch

from llftc_bench.methods import make_method
from tests.test_methods import make_buffer, mlp, params_of, per_task_autograd, rows, sgd_step


def test_er_replay_batch_is_the_current_tasks_entries_plus_k_past_entries():
    t0, t1, t2 = rows(0, 7, seed=1), rows(1, 5, seed=2), rows(2, 4, seed=3)
    buf = make_buffer(t0, t1, t2)
    net0 = mlp()
    er = make_method("er", copy.deepcopy(net0), lr=0.5, replay_batch=3, seed=11)
    stats = er.update(1, buf)
    assert stats["entries"] == 5 and stats["tasks"] == 1     # the train entries: the current task's
    # the reference: the same generator's first draw picks 3 of the 11 past entries (tasks 0 and 2, seq order)
    everything = buf.entries()
    past = everything[everything["task"] != 1]
    pick = torch.randperm(11, generator=torch.Generator().manual_seed(11))[:3]
    batch = torch.cat([buf.entries(tasks=[1]), past[pick]], dim=0)
    torch.testing.assert_close(params_of(er.net), sgd_step(net0, batch, 0.5))
    assert not torch.allclose(params_of(er.net), sgd_step(net0, buf.entries(tasks=[1]), 0.5))


def test_er_without_replay_batch_trains_on_every_entry_and_with_a_large_one_on_all_past():
    buf = make_buffer(rows(0, 7, seed=1), rows(1, 5, seed=2))
    net0 = mlp()
    er = make_method("er", copy.deepcopy(net0), lr=0.5)
    er.update(1, buf)
    torch.testing.assert_close(params_of(er.net), sgd_step(net0, buf.entries(), 0.5))
    big = make_method("er", copy.deepcopy(net0), lr=0.5, replay_batch=50)
    big.update(1, buf)   # all 7 past entries, after the current task's 5: the same mean cross-entropy
    torch.testing.assert_close(params_of(big.net), sgd_step(net0, buf.entries(), 0.5), atol=1e-6, rtol=0)


def test_gem_memory_batch_rows_are_the_gradients_of_k_sampled_entries_per_past_task():
    buf = make_buffer(rows(0, 9, seed=1), rows(3, 2, seed=2), rows(1, 14, seed=3), rows(2, 7, seed=4))
    net = mlp()
    gem = make_method("gem", net, memory_batch=4, seed=5)
    past, G = gem.memory_gradients(1, buf)
    assert past == [0, 2, 3]
    gen = torch.Generator().manual_seed(5)
    feats, acts = [], []
    for k in past:                 # task order; a task of 4 or fewer rows gives all of them, no draw
        e = buf.entries(tasks=[k])
        n = e.batch_size[0]
        if n > 4:
            e = e[torch.randperm(n, generator=gen)[:4]]
        feats.append(e["features"])
        acts.append(e["action"])
    ref = per_task_autograd(net, torch.cat(feats), torch.cat(acts), [4, 4, 2])
    torch.testing.assert_close(G, ref, atol=1e-6, rtol=0)
    full = make_method("gem", net).memory_gradients(1, buf)[1]
    assert not torch.allclose(G[0], full[0])


@pytest.mark.parametrize("name, kwargs, match", [
    ("er", {"replay_batch": 0}, "replay_batch=0: expected an int >= 1"),
    ("gem", {"memory_batch": -2}, "memory_batch=-2: expected an int >= 1"),
])
def test_bad_batch_sizes(name, kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_method(name, mlp(), **kwargs)
