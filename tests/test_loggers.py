"""RunLogger: CSV files hold exactly the logged numbers; wandb offline writes its local run
folder without the network; a missing wandb or a failed wandb.init costs one stderr line
and nothing else."""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path

import pytest

from llftc_bench.outputs.loggers import RunLogger, episode_scalars

EPISODE = {
    "task": 2,
    "scene": "dining",
    "epoch": 1,
    "phase": "test",
    "policy": "llftc",
    "after_task": 3,
    "seed": 12,
    "success": True,
    "actions": 37,
    "failed_actions": 5,
    "chosen_by": {"pi": 20, "pi_theta": 17},
    "wall_time": 0.41,
    "reason": "",
}


def _read_scalar(run_dir: Path, name: str) -> list[tuple[int, float]]:
    lines = (run_dir / "scalars" / f"{name}.csv").read_text().splitlines()
    return [(int(s), float(v)) for s, v in (line.split(",") for line in lines)]


def _our_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("[llftc_bench]")]


def test_episode_scalars_by_hand():
    assert episode_scalars(EPISODE) == {
        "test/llftc/task": 2.0,
        "test/llftc/epoch": 1.0,
        "test/llftc/after_task": 3.0,
        "test/llftc/seed": 12.0,
        "test/llftc/success": 1.0,
        "test/llftc/actions": 37.0,
        "test/llftc/failed_actions": 5.0,
        "test/llftc/chosen_by/pi": 20.0,
        "test/llftc/chosen_by/pi_theta": 17.0,
        "test/llftc/wall_time": 0.41,
    }
    train = {"phase": "train", "policy": "pi", "after_task": None, "success": False, "actions": 200, "reason": "max"}
    assert episode_scalars(train) == {"train/pi/success": 0.0, "train/pi/actions": 200.0}


def test_csv_files_hold_the_logged_numbers(tmp_path, monkeypatch, capsys):
    # "disabled" must never import wandb: with the import made to fail, nothing is reported.
    monkeypatch.setitem(sys.modules, "wandb", None)
    config = {"method": "gem", "buffer": {"capacity": 300}, "lr": float("nan")}
    log = RunLogger(tmp_path / "runs", "gem-cyclic-s0-abc", config, wandb_mode="disabled")
    run_dir = tmp_path / "runs" / "gem-cyclic-s0-abc"
    assert log.run_dir == run_dir
    log.log_scalars({"train/loss": 0.25, "train/buffer_size": 300}, step=0)
    log.log_scalars({"train/loss": 0.125}, step=7)
    log.log_episode(EPISODE, step=4)
    R = [[0.1, 0.0], [0.8, 0.2], [0.6, 0.9]]
    path = log.log_matrix(
        "success_matrix", R, ["before training", "after kitchen", "after dining"], ["kitchen", "dining"]
    )
    log.log_summary({"acc": 0.75, "bwt": float("nan")})
    log.log_summary({"fwt": 0.2, "mean_actions": [10.0, 20.0]})
    log.close()
    log.close()  # twice is fine

    assert _read_scalar(run_dir, "train/loss") == [(0, 0.25), (7, 0.125)]
    assert _read_scalar(run_dir, "train/buffer_size") == [(0, 300.0)]
    assert _read_scalar(run_dir, "test/llftc/actions") == [(4, 37.0)]
    assert _read_scalar(run_dir, "test/llftc/chosen_by/pi_theta") == [(4, 17.0)]
    assert path == run_dir / "success_matrix.csv"
    rows = list(csv.reader(path.open()))
    assert rows[0] == ["row", "kitchen", "dining"]
    assert [r[0] for r in rows[1:]] == ["before training", "after kitchen", "after dining"]
    assert [[float(v) for v in r[1:]] for r in rows[1:]] == R
    assert json.loads((run_dir / "summary.json").read_text()) == {
        "acc": 0.75,
        "bwt": None,
        "fwt": 0.2,
        "mean_actions": [10.0, 20.0],
    }
    assert json.loads((run_dir / "config.json").read_text()) == {
        "method": "gem",
        "buffer": {"capacity": 300},
        "lr": None,
    }
    assert log.wandb_error is None
    assert _our_lines(capsys.readouterr().err) == []


def test_bad_mode_and_bad_matrix_are_named(tmp_path):
    with pytest.raises(ValueError, match="wandb_mode = 'offlne'"):
        RunLogger(tmp_path, "r", {}, wandb_mode="offlne")
    log = RunLogger(tmp_path, "r", {}, wandb_mode="disabled")
    with pytest.raises(ValueError, match="3 row labels"):
        log.log_matrix("m", [[1.0]], ["a", "b", "c"], ["x"])
    log.close()


def test_offline_wandb_writes_local_run_without_network(tmp_path, wandb_env, capsys):
    t0 = time.monotonic()
    log = RunLogger(tmp_path / "runs", "r-offline", {"method": "gem"}, wandb_mode="offline", init_timeout=60)
    assert log.wandb_active, log.wandb_error
    wb_dir = log.wandb_run_dir
    log.log_scalars({"train/loss": 0.5}, step=0)
    log.log_matrix("success_matrix", [[0.0], [1.0]], ["before training", "after kitchen"], ["kitchen"])
    log.log_summary({"acc": 1.0})
    log.close()
    assert time.monotonic() - t0 < 60  # the server address is a closed port: any network wait would show
    # wandb's offline run folder, in the tmp WANDB_DIR, with its data file and the table
    runs = list((wandb_env / "wandb").glob("offline-run-*"))
    assert runs == [wb_dir]
    assert len(list(wb_dir.glob("run-*.wandb"))) == 1
    assert len(list(wb_dir.glob("files/media/table/success_matrix_*.table.json"))) == 1
    # CSV as always
    assert _read_scalar(tmp_path / "runs" / "r-offline", "train/loss") == [(0, 0.5)]
    assert _our_lines(capsys.readouterr().err) == []


def test_missing_wandb_warns_once_and_csv_goes_on(tmp_path, wandb_env, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "wandb", None)  # `import wandb` now raises ImportError
    log = RunLogger(tmp_path / "runs", "r-nowandb", {"method": "gem"}, wandb_mode="offline")
    assert not log.wandb_active
    log.log_scalars({"train/loss": 0.5}, step=3)
    log.log_matrix("success_matrix", [[0.0], [1.0]], ["before training", "after kitchen"], ["kitchen"])
    log.log_summary({"acc": 1.0})
    log.close()
    lines = _our_lines(capsys.readouterr().err)
    assert len(lines) == 1, lines
    assert "wandb" in lines[0] and "CSV only" in lines[0] and "could not be imported" in lines[0]
    assert "could not be imported" in log.wandb_error
    run_dir = tmp_path / "runs" / "r-nowandb"
    assert _read_scalar(run_dir, "train/loss") == [(3, 0.5)]
    assert (run_dir / "success_matrix.csv").exists()
    assert json.loads((run_dir / "summary.json").read_text()) == {"acc": 1.0}
    assert not (wandb_env / "wandb").exists()


def test_online_without_server_warns_once_and_csv_goes_on(tmp_path, wandb_env, capsys):
    # No API key and an unreachable server: wandb.init fails (within init_timeout); the run goes on.
    t0 = time.monotonic()
    log = RunLogger(tmp_path / "runs", "r-online", {"method": "gem"}, wandb_mode="online", init_timeout=15)
    assert time.monotonic() - t0 < 60
    assert not log.wandb_active
    log.log_scalars({"train/loss": 0.5}, step=0)
    log.close()
    lines = _our_lines(capsys.readouterr().err)
    assert len(lines) == 1, lines
    assert "wandb (online) is off" in lines[0]
    assert _read_scalar(tmp_path / "runs" / "r-online", "train/loss") == [(0, 0.5)]
