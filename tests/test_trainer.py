"""The trainer in-process on the real scenes: resuming, stop requests, numerical faults,
GEM's QP fallback, simulator faults, and what run.py logs.

Runs use ``configs/smoke.yaml`` with 2 epochs and 80-action episodes (training episodes
complete, so the buffer fills and pi_theta takes gradient steps); a run takes about 3 s.
"""
from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import quadprog
import torch
from conftest import UNSTABLE, stable  # noqa: F401  (shared by the run and trainer tests)
from mani_skill.utils.structs import Pose
from tensordict import TensorDict

from llftc_bench.cli import run
from llftc_bench.config import parse_cli
from llftc_bench.methods.gem import GEM
from llftc_bench.protocol.faults import simulator_fault
from llftc_bench.protocol.trainer import RunInterrupted
from llftc_bench.sim import state as S

SMOKE2 = ["--config", "configs/smoke.yaml", "--epochs", "2", "--env.max-actions", "80", "--wandb", "disabled"]
#: the smoke schedule: 6 tests of row 0, then the first training episode (kitchen)
FIRST_TRAIN = 6


def make(run_dir: Path, *flags: str) -> run.RunParts:
    cfg = parse_cli([*SMOKE2, *flags])
    return run.build(cfg, run_dir)


def close(envs) -> None:
    for env in envs:
        env.close()


@pytest.mark.parametrize("method, stop", [("gem", FIRST_TRAIN + 3), ("single", FIRST_TRAIN + 3),
                                          ("derpp", FIRST_TRAIN + 3), ("lwf", FIRST_TRAIN + 3),
                                          ("gdumb", FIRST_TRAIN + 4), ("gdumb", FIRST_TRAIN + 5)])
def test_stop_after_then_resume_equals_uninterrupted(tmp_path, method, stop):
    """Stopped after the first training episode (net, buffer with derpp's stored logits, optimizer,
    lwf's frozen copy); gdumb's before row 2 (its fit is made on resume) and in the middle of row 2's tests
    (its fit is not made again: the final net would differ, its fit counter too)."""
    parts = make(tmp_path / "a" / "run", "--method", method)
    parts.trainer.run()
    full = parts.checkpoints.results(parts.trainer).to_json()
    full_buffer = parts.trainer.buffer.entries()
    full_method = parts.trainer.method.state_dict()
    close(parts.envs)
    assert full["status"] == "finished"
    assert sum(e["success"] for e in full["episodes"] if e["phase"] == "train") >= 2  # it learned something

    parts = make(tmp_path / "b" / "run", "--method", method)
    with pytest.raises(RunInterrupted):
        parts.trainer.run(stop_after=stop)
    close(parts.envs)
    assert torch.load(parts.checkpoints.path, weights_only=True)["cursor"] == stop

    parts = make(tmp_path / "b" / "run", "--method", method)
    parts.checkpoints.resume(parts.trainer)
    trainer = parts.trainer
    assert trainer.cursor == stop and len(trainer.buffer) > 0
    trainer.run()
    resumed = parts.checkpoints.results(parts.trainer).to_json()
    close(parts.envs)
    assert stable(resumed) == stable(full)
    held = trainer.buffer.entries()
    assert set(held.keys()) == set(full_buffer.keys())
    for key in held.keys():  # every key, derpp's logits included; B to float32 rounding: one of single's
        equal = torch.equal if key != "B" else lambda a, b: torch.allclose(a, b, rtol=1e-6, atol=0)  # 137 B
        assert equal(full_buffer.get(key), held.get(key)), key  # differs by 4.5e-8 after a resume
    assert ("logits" in full_buffer.keys()) == (method == "derpp")
    state = trainer.method.state_dict()
    assert all(torch.equal(v, state["net"][k]) for k, v in full_method["net"].items())
    assert state["num_steps"] == full_method["num_steps"] and state["extra"].keys() == full_method["extra"].keys()
    if method == "gdumb":
        assert state["extra"] == full_method["extra"]  # as many fits


def test_derpp_stores_the_nets_logits_after_the_episode_before_the_update(tmp_path):
    """Each pair enters the buffer with pi_theta's output as it is after its episode, before the
    update that follows; those logits stay what they were while the net changes."""
    parts = make(tmp_path / "run", "--method", "derpp")
    trainer, method = parts.trainer, parts.trainer.method
    update, seen = method.update, {}

    def checked(task, buffer):
        new = buffer.entries()
        new = new[new.get("episode") == trainer.train_episode]
        if new.batch_size[0]:
            with torch.no_grad():
                assert torch.equal(new.get("logits"), method.net(new.get("features")))
            seen.update(zip(new.get("seq").tolist(), new.get("logits").clone(), strict=True))
        return update(task, buffer)

    method.update = checked
    trainer.run()
    close(parts.envs)
    held = trainer.buffer.entries()
    assert len(set(held.get("episode").tolist())) >= 2  # pairs of two episodes, entered at two different nets
    for seq, logits in zip(held.get("seq").tolist(), held.get("logits"), strict=True):
        assert torch.equal(logits, seen[seq])  # kept as they were stored, while the net moved on
    with torch.no_grad():
        assert not torch.equal(held.get("logits"), method.net(held.get("features")))


def test_gdumb_fits_before_each_test_row_and_never_trains_on_the_stream(tmp_path):
    parts = make(tmp_path / "run", "--method", "gdumb", "--gdumb.steps", "7")
    trainer, method = parts.trainer, parts.trainer.method
    fits = []
    before_test = method.before_test

    def counted(buffer):
        fits.append((trainer.cursor, len(buffer)))
        before_test(buffer)

    method.before_test = counted
    trainer.run()
    close(parts.envs)
    firsts = [i for i, s in enumerate(trainer.schedule) if hasattr(s, "row")
              and (i == 0 or getattr(trainer.schedule[i - 1], "row", None) != s.row)]
    assert [c for c, _ in fits] == firsts and method.fits == len(firsts)
    fitted = sum(1 for _, n in fits if n)
    assert fits[0][1] == 0 and fitted >= 1  # row 0: an empty memory, the untrained fresh net
    assert method.num_steps == 7 * fitted  # only the fits took steps
    losses = [e["loss"] for e in parts.checkpoints.results(trainer).to_json()["episodes"] if e["phase"] == "train"]
    assert all(v is None or math.isnan(v) for v in losses)  # every stream update took no step


def test_request_stop_stops_after_the_step_with_a_checkpoint(tmp_path):
    parts = make(tmp_path / "run", "--checkpoint-every", "5")
    parts.trainer.request_stop("SIGTERM")
    with pytest.raises(RunInterrupted, match=r"stopped after step 1 of 20 \(SIGTERM\)"):
        parts.trainer.run()
    close(parts.envs)
    # a checkpoint is written at the stop even between two regular checkpoints
    assert torch.load(parts.checkpoints.path, weights_only=True)["cursor"] == 1
    assert json.loads((tmp_path / "run" / "results.json").read_text())["progress"]["steps_done"] == 1


def nan_penalty(self, task, buffer):
    return torch.tensor(float("nan"))


def test_nonfinite_loss_stops_as_diverged_and_keeps_the_last_checkpoint(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(GEM, "loss_penalty", nan_penalty)
    rc = run.main([*SMOKE2, "--output", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == run.EXIT_NONFINITE
    assert "Traceback" not in err
    (run_dir,) = tmp_path.iterdir()
    assert (f"error: training diverged: method 'gem', task 0 = kitchen, training episode 0, update 0 (step 0 of 2): "
            f"loss NaN/inf is not finite; {run_dir / 'results.json'} says status 'diverged' (6 steps done), "
            f"checkpoint {run_dir / 'checkpoint.pt'} (6 steps) kept.") in err
    ckpt = torch.load(run_dir / "checkpoint.pt", weights_only=True)
    assert ckpt["cursor"] == FIRST_TRAIN and len(ckpt["episodes"]) == FIRST_TRAIN
    assert all(e["phase"] == "test" for e in ckpt["episodes"])
    res = json.loads((run_dir / "results.json").read_text())
    assert res["status"] == "diverged" and res["progress"]["steps_done"] == FIRST_TRAIN
    assert len(res["episodes"]) == FIRST_TRAIN
    d = res["divergence"]
    assert (d["task"], d["scene"], d["train_episode"], d["update"], d["step"], d["loss"], d["bound"]) == \
        (0, "kitchen", 0, 0, 0, None, 1e6)             # NaN is written as null
    assert "method 'gem', task 0, update 0, step 0: loss is nan" in d["message"]
    # a resume of it is refused before anything is built, naming what diverged
    rc = run.main(["--resume", str(run_dir)])
    err = capsys.readouterr().err
    assert rc == run.EXIT_USAGE
    assert f"--resume {run_dir}: that run diverged (task 0 = kitchen, update 0" in err
    assert "a resume would repeat the same step with the same numbers" in err
    rc = run.main([*SMOKE2, "--output", str(tmp_path)])
    assert rc == run.EXIT_USAGE
    assert "already holds a diverged run; pass --overwrite to replace it\n" in capsys.readouterr().err


def test_gem_qp_failure_falls_back_and_is_counted(tmp_path, monkeypatch, capsys):
    def fail(*args, **kwargs):
        raise ValueError("constraints are inconsistent, no solution")

    monkeypatch.setattr(quadprog, "solve_qp", fail)
    # 30 steps per update: the current task's gradient conflicts with the past task's
    rc = run.main([*SMOKE2, "--policy.steps", "30", "--output", str(tmp_path)])
    assert rc == 0, capsys.readouterr().err
    (run_dir,) = tmp_path.iterdir()
    stats = json.loads((run_dir / "results.json").read_text())["method_stats"]
    assert stats["fallbacks"] > 0
    assert stats["fallbacks"] == stats["projections"]  # every solve failed, every one fell back
    assert stats["step_fallbacks"] == stats["step_projections"]  # the step QP (Adam) too


def test_apple_below_the_floor_ends_the_episode_as_a_failure(tmp_path, monkeypatch):
    parts = make(tmp_path / "run")
    trainer, envs = parts.trainer, parts.envs
    kitchen = trainer.slots[0].env
    real = kitchen.step_action
    calls = {"n": 0}

    def step_then_drop(verb, obj=-1):
        out = real(verb, obj)
        calls["n"] += 1
        if calls["n"] >= 3:  # from the third action on: the apple is under the floor
            apple = kitchen.sim_env.pickables["apple"]
            apple.set_pose(Pose.create_from_pq(p=[0.5, 0.5, -0.8]))
            kitchen.state = kitchen.perception.read()
        return out

    monkeypatch.setattr(kitchen, "step_action", step_then_drop)
    with pytest.raises(RunInterrupted):
        trainer.run(stop_after=FIRST_TRAIN + 1)  # row 0's tests and the first (kitchen) training episode
    close(envs)
    eps = json.loads((tmp_path / "run" / "results.json").read_text())["episodes"]
    kitchen_eps = [e for e in eps if e["scene"] == "kitchen"]
    assert [e["phase"] for e in kitchen_eps] == ["test"] * 3 + ["train"]
    for e in kitchen_eps:
        assert not e["success"]
        assert e["reason"] == "simulator fault: 'apple' fell through the floor (z = -0.80 m at (0.50, 0.50))"
    living = [e for e in eps if e["scene"] == "living"]
    assert living and not any(e["reason"].startswith("simulator fault") for e in living)


def fake_env(agent=(0.0, 0.0, 1.1), heading=0.0, apple=(1.0, 1.0, 0.9), mug=(0.0, -1.0, 0.8)):
    state = TensorDict({S.AGENT_POS: torch.tensor(agent), S.HEADING: torch.tensor([heading]),
                        S.OBJECT_POS: torch.tensor([apple, mug, (2.0, 1.9, 0.0)])}, batch_size=[])
    return SimpleNamespace(state=state, room_bounds=(-2.5, -2.0, 2.5, 2.0),
                           object_names=("apple", "mug", "fridge"),
                           layout=SimpleNamespace(objects={"apple": None, "mug": None}))


@pytest.mark.parametrize("kwargs, reason", [
    ({}, None),
    ({"apple": (2.7, 1.0, 0.9)}, None),  # within the 0.25 m margin
    ({"agent": (math.nan, 0.0, 1.1)}, "simulator fault: the robot state diverged (agent_pos, heading = "
                                      "[nan, 0.0, 1.100000023841858, 0.0])"),
    ({"heading": math.inf}, "simulator fault: the robot state diverged"),
    ({"agent": (3.0, 0.0, 1.1)}, "simulator fault: the robot base left the room: at (3.00, 0.00), the floor "
                                 "spans (-2.50, -2.00) to (2.50, 2.00)"),
    ({"mug": (0.0, -1.0, -0.06)}, "simulator fault: 'mug' fell through the floor (z = -0.06 m at (0.00, -1.00))"),
    ({"apple": (1.0, 2.3, 0.9)}, "simulator fault: 'apple' left the room: at (1.00, 2.30, 0.90)"),
    ({"mug": (0.0, math.nan, 0.8)}, "simulator fault: the state of 'mug' diverged"),
])
def test_simulator_fault_by_hand(kwargs, reason):
    got = simulator_fault(fake_env(**kwargs))
    if reason is None:
        assert got is None
    else:
        assert got is not None and got.startswith(reason), got


def read_csv(path: Path) -> list[list[str]]:
    with path.open() as fh:
        return list(csv.reader(fh))


def test_run_logs_matrices_summary_config_and_episodes(tmp_path, monkeypatch, capsys):
    """--wandb offline without the wandb package: one line says so, CSV has everything."""
    monkeypatch.setitem(sys.modules, "wandb", None)  # import wandb -> ImportError
    rc = run.main([*SMOKE2, "--wandb", "offline", "--output", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert err.count("wandb (offline) is off") == 1
    (run_dir,) = tmp_path.iterdir()
    res = json.loads((run_dir / "results.json").read_text())
    for policy in ("llftc", "pi_theta", "pi"):
        for what in ("success", "actions"):
            rows = read_csv(run_dir / "matrices" / f"{policy}_{what}.csv")
            assert rows[0] == ["row", "kitchen", "living"]
            assert [r[0] for r in rows[1:]] == ["before training", "after kitchen", "after living",
                                                "epoch 2 after kitchen", "epoch 2 after living"]
            m = res["policies"][policy]
            want = [*m[what], m["c1.1"][what], m["c1.2"][what]]  # eval.pass_rows: the whole last pass
            assert [[float(c) if c not in ("", "None", "nan") else None for c in r[1:]] for r in rows[1:]] == \
                [[None if v is None else float(v) for v in r] for r in want]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["acc"] == res["metrics"]["acc"] and summary["status"] == "finished"
    assert summary["pi_theta/acc"] == res["metrics_by_policy"]["pi_theta"]["acc"]
    assert summary["method_stats/fallbacks"] == res["method_stats"]["fallbacks"]
    config = json.loads((run_dir / "config.json").read_text())
    assert config["config_hash"] == res["config_hash"] and config["epochs"] == 2
    actions = [ln.split(",") for ln in (run_dir / "scalars" / "train" / "pi" / "actions.csv").read_text().split()]
    train = [(i, e) for i, e in enumerate(res["episodes"]) if e["phase"] == "train"]
    assert [(int(s), float(v)) for s, v in actions] == [(i, float(e["actions"])) for i, e in train]


def test_a_test_of_task_j_acts_with_the_methods_net_for_j(tmp_path):
    """single: task j's own network; every other method: the one pi_theta."""
    import numpy as np

    for method in ("single", "gem"):
        parts = make(tmp_path / method, "--method", method)
        trainer = parts.trainer
        rng = np.random.default_rng(0)
        for j in (0, 1):
            net = trainer.method.net_for(j)
            assert trainer._actor("pi_theta", rng, j).net is net
            assert trainer._actor("llftc", rng, j).greedy.net is net
        assert (trainer.method.net_for(0) is trainer.method.net_for(1)) == (method == "gem")
        close(parts.envs)
