"""Every method of METHODS runs the smoke config end to end on the real scenes."""
from __future__ import annotations

import json

import pytest

from llftc_bench import run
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
