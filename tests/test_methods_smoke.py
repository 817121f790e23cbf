"""Every method of METHODS runs the smoke config end to end on the real scenes."""
from __future__ import annotations

import json

import pytest

from llftc_bench.cli import run
from llftc_bench.methods import METHODS


@pytest.mark.parametrize("method", sorted(METHODS))
def test_method_runs_the_smoke_config(method, tmp_path):
    rc = run.main(["--method", method, "--config", "configs/smoke.yaml", "--output", str(tmp_path),
                   "--wandb", "disabled"])
    assert rc == 0
    (results_file,) = tmp_path.glob("*/results.json")
    res = json.loads(results_file.read_text())
    assert res["status"] == "finished" and res["method"] == method
    R = res["matrices"]["success"]
    assert len(R) == 3 and all(len(row) == 2 for row in R)  # smoke: 2 tasks -> (T+1) x T
    assert all(v in (0.0, 1.0) for row in R for v in row)  # one test episode per cell
    train = [e for e in res["episodes"] if e["phase"] == "train"]
    learns = METHODS[method].learns
    assert (len(train) == 2) if learns else (train == [])  # one epoch over the two tasks
    main = {"pi_only": "pi", "random": "random"}.get(method, "llftc")
    assert main in res["policies"] and set(res["metrics"]) >= {"acc", "bwt", "fwt", "forgetting"}


def test_leaderboard_from_two_tiny_real_runs(tmp_path):
    import csv

    from llftc_bench.cli import leaderboard

    runs = tmp_path / "runs"
    for seed in ("0", "1"):
        assert run.main(["--method", "gem", "--config", "configs/smoke.yaml", "--seed", seed, "--output", str(runs),
                         "--wandb", "disabled"]) == 0
    results = [json.loads(p.read_text()) for p in sorted(runs.glob("*/results.json"))]
    assert len(results) == 2 and results[0]["config_hash"] == results[1]["config_hash"]
    assert all(r["metrics"]["acc"] is not None and r["metrics"]["bwt"] is not None for r in results)
    assert leaderboard.main(["--runs", str(runs), "--out", str(tmp_path / "lb")]) == 0
    with (tmp_path / "lb" / "results.csv").open() as fh:
        (row,) = list(csv.DictReader(fh))
    assert row["method"] == "gem" and row["seeds"] == "2"
    for key in ("acc", "bwt", "action_ratio_vs_pi"):
        vals = [r["metrics"][key] for r in results]
        if any(v is None for v in vals):
            continue
        # two seeds: the mean, and the 90% bootstrap interval of a mean of two values is [min, max]
        assert float(row[f"{key}_mean"]) == pytest.approx(sum(vals) / 2)
        assert float(row[f"{key}_low"]) == pytest.approx(min(vals))
        assert float(row[f"{key}_high"]) == pytest.approx(max(vals))
    assert float(row["wall_time_s_mean"]) == pytest.approx(sum(r["wall_time_s"] for r in results) / 2)
