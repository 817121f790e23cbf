"""wandb as its users expect, offline: project, entity, group, tags and run id read back from
the offline run's data file; a resumed run continues the same wandb run; plots are logged."""
from __future__ import annotations

import struct
import time
from pathlib import Path

from wandb.proto import wandb_internal_pb2

from llftc_bench.cli import run
from llftc_bench.config import config_hash, order_id, parse_cli
from llftc_bench.outputs.loggers import WANDB_ID_FILE, RunLogger
from llftc_bench.protocol.trainer import Trainer


def records(path: Path) -> list:
    """The protobuf records of a ``.wandb`` file: wandb's log format (a 7-byte header
    ``:W&B`` + magic + version, then 32 KiB blocks of records: CRC32 (4), length (2), type
    (1: full, 2: first, 3: middle, 4: last), data; a block tail under 7 bytes is padding)."""
    data = path.read_bytes()
    assert data[:4] == b":W&B"
    pos, block, out, buf = 7, 32768, [], b""
    while pos + 7 <= len(data):
        left = block - pos % block
        if left < 7:
            pos += left
            continue
        _crc, length, kind = struct.unpack("<IHB", data[pos:pos + 7])
        if length == 0 and kind == 0:
            pos += left
            continue
        buf += data[pos + 7:pos + 7 + length]
        pos += 7 + length
        if kind in (1, 4):
            rec = wandb_internal_pb2.Record()
            rec.ParseFromString(buf)
            out.append(rec)
            buf = b""
    return out


def run_records(wandb_dir: Path, timeout: float = 20.0) -> list:
    """The ``run`` record of every offline run under ``wandb_dir``, oldest first. wandb's service
    may still be writing a run's file when ``finish()`` has returned on a loaded machine, so a
    file without its run record is read again until ``timeout`` seconds have passed."""
    out = []
    for folder in sorted(wandb_dir.glob("offline-run-*")):
        deadline = time.monotonic() + timeout
        while True:
            runs = [r.run for r in records(next(folder.glob("run-*.wandb"))) if r.WhichOneof("record_type") == "run"]
            if runs or time.monotonic() > deadline:
                break
            time.sleep(0.2)
        assert runs, f"{folder}: no run record after {timeout} s"
        out.append(runs[0])
    return out


def test_project_entity_group_tags_and_resumed_id(tmp_path, wandb_env):
    for _ in range(2):  # the second logger of the same run folder is a resumed run
        log = RunLogger(tmp_path / "runs", "r1", {"method": "gem"}, wandb_mode="offline", project="proj",
                        entity="team", group="abc123", tags=["gem", "cyclic", "o4b04"], init_timeout=60)
        assert log.wandb_active, log.wandb_error
        log.log_scalars({"x": 1.0}, step=0)
        log.close()
    run_id = (tmp_path / "runs" / "r1" / WANDB_ID_FILE).read_text().strip()
    got = run_records(wandb_env / "wandb")
    assert len(got) == 2
    for r in got:
        assert (r.run_id, r.project, r.entity, r.run_group, list(r.tags)) == (
            run_id, "proj", "team", "abc123", ["gem", "cyclic", "o4b04"])
    # another run folder: another id
    RunLogger(tmp_path / "runs", "r2", {}, wandb_mode="offline", init_timeout=60).close()
    assert (tmp_path / "runs" / "r2" / WANDB_ID_FILE).read_text().strip() != run_id


def test_cli_run_and_resume_are_one_wandb_run_with_plots(tmp_path, wandb_env, monkeypatch):
    flags = ["--config", "configs/smoke.yaml", "--epochs", "1", "--env.max-actions", "40", "--wandb", "offline",
             "--wandb-project", "llftc-test", "--wandb-entity", "lab", "--output", str(tmp_path / "runs"),
             "--run-name", "r"]
    cfg = parse_cli(flags)
    assert config_hash(cfg) == config_hash(parse_cli(flags[:-6]))  # project/entity: not part of the hash
    real_run = Trainer.run
    monkeypatch.setattr(Trainer, "run", lambda self, stop_after=None: real_run(self, stop_after=4))
    assert run.main(flags) != 0  # stopped after 4 steps, with a checkpoint
    monkeypatch.setattr(Trainer, "run", real_run)
    assert run.main(["--resume", str(tmp_path / "runs" / "r")]) == 0
    first, resumed = run_records(wandb_env / "wandb")
    run_id = (tmp_path / "runs" / "r" / WANDB_ID_FILE).read_text().strip()
    for r in (first, resumed):
        assert (r.run_id, r.project, r.entity, r.run_group) == (run_id, "llftc-test", "lab", config_hash(cfg))
        assert list(r.tags) == [cfg.method, cfg.protocol, f"o{order_id(cfg)}"]
    last = sorted((wandb_env / "wandb").glob("offline-run-*"))[-1]
    images = sorted(p.name for p in last.glob("files/media/images/plots/*.png"))
    assert [n.rsplit("_", 2)[0] for n in images] == ["actions_over_training", "success_matrix"], images
    assert (tmp_path / "runs" / "r" / "plots" / "success_matrix.png").is_file()
