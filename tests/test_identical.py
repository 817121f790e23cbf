"""Rows identical to another row (llftc_bench/analysis/identical.py): real smoke runs of one task,
where GEM has no past task to project against and must train as finetune does, and the
committed paper leaderboard, where gem, agem and ewc_online equal finetune in every run."""
from __future__ import annotations

import copy
import csv
import json
from pathlib import Path

import pytest

from llftc_bench.analysis.identical import fingerprint, same_runs
from llftc_bench.cli import leaderboard, run
from llftc_bench.protocol.results import read_results

REPO = Path(__file__).resolve().parents[1]
#: the smoke config on its first scene only (one task, so GEM has no past task), with the 2 epochs and
#: 80-action episodes of tests/test_run.py, so that training episodes complete and pi_theta is updated
ONE_TASK = ["--config", "configs/smoke.yaml", "--scenes", "kitchen", "--tasks", "pickup_apple", "--epochs", "2",
            "--env.max-actions", "80", "--wandb", "disabled"]


@pytest.fixture(scope="module")
def one_task(tmp_path_factory):
    """gem, finetune and random on one task (seed 0), and the leaderboard of the three."""
    tmp = tmp_path_factory.mktemp("identical")
    for method in ("gem", "finetune", "random"):
        assert run.main(["--method", method, *ONE_TASK, "--output", str(tmp / "runs")]) == 0
    assert leaderboard.main(["--runs", str(tmp / "runs"), "--out", str(tmp / "lb")]) == 0
    with (tmp / "lb" / "results.csv").open() as fh:
        rows = {r["method"]: r for r in csv.DictReader(fh)}
    return tmp, rows, (tmp / "lb" / "README.md").read_text()


def test_gem_without_a_past_task_is_marked_identical_to_finetune(one_task):
    tmp, rows, readme = one_task
    gem = read_results(next((tmp / "runs").glob("gem-*")))
    finetune = read_results(next((tmp / "runs").glob("finetune-*")))
    assert gem.method_stats["projections"] == 0.0
    losses = [e.loss for e in gem.episodes if e.phase == "train"]
    assert len(losses) == 2 and all(v == v for v in losses)  # two updates, each with a loss
    assert [e.loss for e in gem.episodes if e.phase == "train"] == [e.loss for e in finetune.episodes
                                                                     if e.phase == "train"]
    assert rows["gem"]["identical_to"] == "finetune" and rows["finetune"]["identical_to"] == "gem"
    assert f"- gem ({rows['gem']['protocol']}, {rows['gem']['config_hash']}): identical to finetune" in readme
    assert "identical to finetune: no projection happened (`method_stats.projections` is 0 in each of its 1 runs" \
        in readme


def test_a_row_of_other_episodes_is_not_marked(one_task):
    tmp, rows, readme = one_task
    assert rows["random"]["identical_to"] == ""
    assert not any(ln.startswith("- random (") for ln in readme.splitlines())  # not in the section
    assert "- gem (" in readme
    random = read_results(next((tmp / "runs").glob("random-*")))
    finetune = read_results(next((tmp / "runs").glob("finetune-*")))
    assert not same_runs([fingerprint(random)], [fingerprint(finetune)])


def test_a_loss_beyond_float32_rounding_or_another_count_breaks_identity(one_task):
    tmp, _, _ = one_task
    gem = read_results(next((tmp / "runs").glob("gem-*")))
    train = next(i for i, e in enumerate(gem.episodes) if e.phase == "train" and e.loss == e.loss)
    assert same_runs([fingerprint(gem)], [fingerprint(copy.deepcopy(gem))])
    rounded, moved, counted, slower = (copy.deepcopy(gem) for _ in range(4))
    rounded.episodes[train].loss *= 1 + 2e-7  # a float32 ulp or so: the same computation
    moved.episodes[train].loss *= 1 + 1e-4
    counted.episodes[-1].failed_actions = (counted.episodes[-1].failed_actions or 0) + 1
    assert same_runs([fingerprint(gem)], [fingerprint(rounded)])
    assert not same_runs([fingerprint(gem)], [fingerprint(moved)])
    assert not same_runs([fingerprint(gem)], [fingerprint(counted)])
    slower.episodes[-1].wall_time = (slower.episodes[-1].wall_time or 0.0) + 99.0  # not compared
    assert fingerprint(slower) == fingerprint(gem)


def test_committed_paper_rows_of_finetune_under_other_names_are_marked():
    paper = REPO / "leaderboards" / "paper"
    with (paper / "results.csv").open() as fh:
        marked = {r["method"]: r["identical_to"].split() for r in csv.DictReader(fh)}
    assert marked["gem"][0] == marked["agem"][0] == marked["ewc_online"][0] == "finetune"
    assert sorted(marked["finetune"]) == ["agem", "ewc_online", "gem"]
    assert all(marked[m] == [] for m in ("ewc", "er", "joint", "single", "pi_only", "random"))
    # by hand from the files: every gem run's test outcomes equal finetune's of the same seed and order
    for f in sorted((paper / "runs").glob("gem-*/results.json")):
        other = next((paper / "runs").glob(f.parent.name.replace("gem-", "finetune-").rsplit("-", 2)[0] + "-*-"
                                           + f.parent.name.rsplit("-", 1)[1]))
        a, b = (json.loads(p.read_text())["episodes"] for p in (f, other / "results.json"))
        assert [(e["success"], e["actions"], e["failed_actions"]) for e in a] == \
            [(e["success"], e["actions"], e["failed_actions"]) for e in b]
    readme = (paper / "README.md").read_text()
    assert "- gem (cyclic, b69d04d5bb3f): identical to finetune: no projection happened" in readme
    assert "- ewc_online (cyclic, 6acd4e60fe84): identical to finetune;" in readme
