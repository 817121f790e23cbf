"""``python -m llftc_bench.tune``: a value chosen on validation seeds, test seeds refused."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from llftc_bench.cli import tune
from llftc_bench.experiments import tuning
from llftc_bench.protocol.seeds import VALIDATION_SEEDS_START, is_validation_seed, seed_split_problems

REPO = Path(__file__).resolve().parents[1]
SMOKE = str(REPO / "configs" / "smoke.yaml")


def test_the_seed_split():
    assert VALIDATION_SEEDS_START == 1000
    assert not is_validation_seed(0) and not is_validation_seed(999) and is_validation_seed(1000)
    assert seed_split_problems([1000, 1001]) == []
    (line,) = seed_split_problems([1000, 2])
    assert line.startswith("seed 2 is a test seed: run seeds >= 1000 are validation seeds") and "Fix: " in line


def test_choose_is_the_first_largest_finite_mean():
    assert tuning.choose([0.2, 0.5, 0.5, 0.1]) == 1
    assert tuning.choose([math.nan, 0.0, -1.0]) == 1
    assert tuning.choose([math.nan]) is None
    # float noise is a tie: two means of per-seed ACCs printed as 0.83 and 0.8300000000000001
    assert tuning.choose([0.83, 0.8300000000000001]) == 0 and tuning.choose([0.8300000000000001, 0.83]) == 0
    assert tuning.choose([0.83, 0.8300001]) == 1


@pytest.mark.parametrize("argv, needles", [
    (["--seeds", "1000,7"], ["--seeds: seed 7 is a test seed", "run seeds >= 1000 are validation seeds",
                             "llftc_bench/protocol/seeds.py", "Fix: pass seeds from 1000 on"]),
    (["--param", "gem.eps"], ["'gem.eps' belongs to method section 'gem', which method 'ewc' does not read"]),
    (["--values", "1,1"], ["--values '1,1': expected at least one value, each listed once"]),
    (["--param", "ewc.lamda"], ["--param ewc.lamda = '1'"]),
])
def test_bad_arguments_are_refused_before_anything_runs(argv, needles, tmp_path, capsys):
    base = {"--config": SMOKE, "--method": "ewc", "--param": "ewc.lambda", "--values": "1,1000",
            "--seeds": "1000", "--output": str(tmp_path / "out")}
    base.update(dict(zip(argv[::2], argv[1::2], strict=True)))
    rc = tune.main([a for kv in base.items() for a in kv])
    err = capsys.readouterr().err
    assert rc == 2
    for needle in needles:
        assert needle in err, err
    assert not (tmp_path / "out").exists()


def test_tuning_on_the_smoke_config_chooses_the_argmax_and_skips_finished_runs(tmp_path):
    out = tmp_path / "tune"
    argv = [sys.executable, "-m", "llftc_bench.tune", "--config", SMOKE, "--method", "ewc", "--param", "ewc.lambda",
            "--values", "1,1000", "--seeds", "1000", "--output", str(out), "--workers", "2"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    p = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    record = json.loads((out / "tune-ewc-ewc.lambda.json").read_text())
    assert [r["value"] for r in record["values"]] == [1, 1000] and record["seeds"] == [1000]
    # the recorded scores are pi_theta's summary ACC of each run's results.json, read here independently
    for r in record["values"]:
        (name,) = r["runs"]
        res = json.loads((out / name / "results.json").read_text())
        assert res["seed"] == 1000 and res["status"] == "finished"
        assert res["config"]["ewc"]["lambda"] == r["value"]
        assert r["acc_per_seed"] == {"1000": res["metrics_by_policy"]["pi_theta"]["acc"]}
        assert r["acc_mean"] == res["metrics_by_policy"]["pi_theta"]["acc"] and r["n_seeds"] == 1
    means = [r["acc_mean"] for r in record["values"]]
    first_best = next(r["value"] for r in record["values"] if r["acc_mean"] == max(means))
    assert record["chosen"] == first_best
    # the printed table holds the same numbers and marks the chosen row
    lines = p.stdout.splitlines()
    for r in record["values"]:
        (row,) = [ln for ln in lines if ln.split()[:2] == [str(r["value"]), f"{r['acc_mean']:.4f}"]]
        assert row.endswith("<- chosen") == (r["value"] == record["chosen"])
    assert f"chosen: ewc.lambda = {record['chosen']}" in p.stdout
    again = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert again.returncode == 0 and "2 runs in" in again.stdout and "2 finished (skipped)" in again.stdout
    assert json.loads((out / "tune-ewc-ewc.lambda.json").read_text()) == record


def test_the_helpers_of_the_task_floor_on_hand_numbers():
    # two seeds of three tasks: per task (0.6+0.4)/2, (1.0+0.0)/2, (0.5+0.7)/2
    assert tuning.task_means([[0.6, 1.0, 0.5], [0.4, 0.0, 0.7]]) == pytest.approx([0.5, 0.5, 0.6])
    assert tuning.lowest([0.5, 0.5, 0.6]) == 0.5 and math.isnan(tuning.lowest([0.9, math.nan])) and math.isnan(tuning.lowest([]))
    assert tuning.eligible([0.5, 0.6], 0.5) and not tuning.eligible([0.49, 0.9], 0.5) and tuning.eligible([0.0], None)
    assert not tuning.eligible([math.nan, 0.9], 0.0)


def test_several_params_expand_to_their_grid_first_name_slowest():
    runs = tuning.grid(SMOKE, "ewc", ["ewc.lambda", "policy.steps"], [["1", "1000"], ["1", "3"]], [1000, 1001], None)
    assert [combo for combo, _ in runs] == [("1", "1"), ("1", "3"), ("1000", "1"), ("1000", "3")]
    names = {spec.name for _, specs in runs for spec in specs}
    assert len(names) == 8 and all(len(specs) == 2 for _, specs in runs)   # a config hash per combination
    for (lam, steps), specs in runs:
        assert [s.seed for s in specs] == [1000, 1001]
        for s in specs:
            flags = dict(zip(s.args[::2], s.args[1::2], strict=False))
            assert flags["--ewc.lambda"] == lam and flags["--policy.steps"] == steps, s.args
    with pytest.raises(tuning.TuneError, match="2 --param and 1 --values: expected one --values after each --param"):
        tuning.grid(SMOKE, "ewc", ["ewc.lambda", "policy.steps"], [["1"]], [1000], None)
    with pytest.raises(tuning.TuneError, match="expected each name once"):
        tuning.grid(SMOKE, "ewc", ["policy.lr", "policy.lr"], [["0.1"], ["0.2"]], [1000], None)


def test_a_grid_run_writes_the_names_and_the_per_task_accuracy_of_each_combination(tmp_path):
    out = tmp_path / "tune"
    argv = [sys.executable, "-m", "llftc_bench.tune", "--config", SMOKE, "--method", "ewc", "--param", "ewc.lambda",
            "--values", "1000", "--param", "policy.steps", "--values", "2", "--seeds", "1000", "--output", str(out),
            "--workers", "1", "--task-floor", "0"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    p = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    record = json.loads((out / "tune-ewc-ewc.lambda+policy.steps.json").read_text())
    assert record["param"] == ["ewc.lambda", "policy.steps"] and record["task_floor"] == 0
    (row,) = record["values"]
    assert row["value"] == {"ewc.lambda": 1000, "policy.steps": 2} and record["chosen"] == row["value"]
    (name,) = row["runs"]
    res = json.loads((out / name / "results.json").read_text())
    assert res["config"]["ewc"]["lambda"] == 1000 and res["config"]["policy"]["steps"] == 2
    assert row["task_acc"] == res["policies"]["pi_theta"]["final"]["success"]   # one seed: its last test row
    assert "chosen: ewc.lambda+policy.steps = 1000,2" in p.stdout
