"""Every ``--method`` name (the learning rules of METHODS and the baselines) runs the smoke
config end to end on the real scenes."""
from __future__ import annotations

import dataclasses
import json

import pytest

from llftc_bench.cli import run
from llftc_bench.cli.build import method_kwargs
from llftc_bench.config import parse_cli
from llftc_bench.config.fields import setting
from llftc_bench.methods import METHODS, Method
from llftc_bench.protocol.plan import method_names, plan_for


@pytest.mark.parametrize("method", sorted(method_names()))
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
    learns = plan_for(method).learns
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


# ----------------------------------------------------------------------------- adding a method


@dataclasses.dataclass(frozen=True)
class DampedConfig:
    """The config section of the method below: its one hyperparameter."""

    damping: float = setting(1.0, "factor on the learning rate, > 0")


class Damped(Method):
    """A new learning rule with one hyperparameter: fine-tuning at ``damping * lr``."""

    name = "damped"
    config_section = "damped"
    config = DampedConfig
    built: list[Damped] = []

    def __init__(self, net, *, damping: float = 1.0, **base):
        super().__init__(net, **base)
        self.damping = damping
        for group in self.optimizer.param_groups:
            group["lr"] = self.lr * damping
        Damped.built.append(self)


def test_a_new_method_is_its_class_and_a_registry_line(tmp_path, monkeypatch):
    """Registered here, in the test: no change to run.py, the config or the trainer."""
    monkeypatch.setitem(METHODS, "damped", Damped)
    monkeypatch.setattr(Damped, "built", [])
    rc = run.main(["--method", "damped", "--config", "configs/smoke.yaml", "--damped.damping", "0.25",
                   "--output", str(tmp_path), "--wandb", "disabled"])
    assert rc == 0
    (method,) = Damped.built
    assert method.damping == 0.25 and method.optimizer.param_groups[0]["lr"] == 0.25 * 0.001
    # it learned: the smoke run's kitchen episode does not complete in 30 actions (no pairs, no
    # update), living's does: one update of 2 steps (policy.steps in configs/smoke.yaml)
    assert (method.num_updates, method.num_steps) == (1, 2)
    (results_file,) = tmp_path.glob("*/results.json")
    res = json.loads(results_file.read_text())
    assert res["method"] == "damped" and res["config"]["damped"] == {"damping": 0.25}
    assert set(res["policies"]) == {"llftc", "pi_theta", "pi"}  # a learning rule: the learned plan


def test_the_shipped_methods_get_their_sections_hyperparameters():
    cfg = parse_cli(["--config", "configs/smoke.yaml", "--method", "ewc_online", "--ewc.lambda", "7",
                     "--ewc.gamma", "0.5"])
    assert method_kwargs(cfg) == dict(lr=0.001, steps=2, batch_size=None, seed=0, optimizer="adam",
                                      max_loss=1e6, ewc_lambda=7.0, gamma=0.5)
    gem = parse_cli(["--config", "configs/smoke.yaml", "--gem.memory-strength", "0.3"])
    assert {k: method_kwargs(gem)[k] for k in ("memory_strength", "eps")} == {"memory_strength": 0.3, "eps": 1e-3}
    assert "sample_size" not in method_kwargs(gem)
