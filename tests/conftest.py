"""Shared fixtures. Scenes are real ManiSkill scenes (CPU PhysX); building one takes
about 0.3 s, so tests that only read a scene share one per (scene, backend). The smoke sweep
(4 real runs) is run once per test session for the files that only read it."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from filelock import FileLock

from llftc_bench.env.llftc_env import LLfTCEnv

REPO = Path(__file__).resolve().parents[1]
#: the modules that take seconds to import: what a refusal should not need
HEAVY = ("torch", "torchrl", "tensordict", "sapien", "mani_skill")


def repo_env() -> dict[str, str]:
    """The environment for a CLI subprocess (``python -m llftc_bench.X``) that must import this
    checkout's package: this environment with the repository first on ``PYTHONPATH``."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p)}


@pytest.fixture(scope="session")
def env_cache():
    envs: dict[tuple, LLfTCEnv] = {}

    def get(scene: str, navigation: str = "physical", grasp: str = "magic", task: str | None = None) -> LLfTCEnv:
        key = (scene, navigation, grasp, task)
        if key not in envs:
            envs[key] = LLfTCEnv(scene, task, navigation=navigation, grasp=grasp, seed=0)
        return envs[key]

    yield get
    for env in envs.values():
        env.close()


@pytest.fixture(scope="session")
def smoke_sweep(tmp_path_factory, worker_id) -> tuple[Path, Path, str]:
    """``python -m llftc_bench.compare baselines/smoke.yaml --workers 2`` (its 4 smoke runs,
    local launcher) in a subprocess, as a user runs it, once per test session: (runs folder,
    leaderboard folder, compare's stdout). Under pytest-xdist the first worker to ask runs it
    in the session's shared temporary folder and the others wait on its lock. Tests copy the
    runs before changing them."""
    shared = tmp_path_factory.mktemp("smoke_sweep") if worker_id == "master" else \
        tmp_path_factory.getbasetemp().parent / "smoke_sweep"
    shared.mkdir(exist_ok=True)
    done = shared / "stdout.txt"
    with FileLock(str(shared / "lock")):
        if not done.exists():
            p = subprocess.run([sys.executable, "-m", "llftc_bench.compare", str(REPO / "baselines" / "smoke.yaml"),
                                "--workers", "2", "--output", str(shared / "runs"), "--leaderboard-out",
                                str(shared / "lb")], cwd=REPO, env=repo_env(), capture_output=True, text=True, timeout=300)
            assert p.returncode == 0, p.stdout + p.stderr
            done.write_text(p.stdout)
    return shared / "runs", shared / "lb", done.read_text()


#: result-file keys that differ between two runs of one config (timings and memory)
UNSTABLE = ("wall_time", "wall_time_s", "peak_rss_mb")


def stable(x):
    """``x`` without the keys of :data:`UNSTABLE`, at any depth."""
    if isinstance(x, dict):
        return {k: stable(v) for k, v in x.items() if k not in UNSTABLE}
    if isinstance(x, list):
        return [stable(v) for v in x]
    return x


@pytest.fixture
def wandb_env(tmp_path, monkeypatch):
    """wandb isolated in tmp_path: its own WANDB_DIR and HOME (no ~/.netrc key), no API key,
    and a server address on a closed local port, so any attempt to reach a server fails."""
    monkeypatch.setenv("WANDB_DIR", str(tmp_path / "wandb_dir"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setenv("WANDB_CONFIG_DIR", str(tmp_path / "home" / ".config" / "wandb"))
    monkeypatch.setenv("WANDB_CACHE_DIR", str(tmp_path / "home" / ".cache" / "wandb"))
    monkeypatch.setenv("WANDB_BASE_URL", "http://127.0.0.1:9")
    monkeypatch.setenv("WANDB_SILENT", "true")
    monkeypatch.delenv("WANDB_API_KEY", raising=False)
    monkeypatch.delenv("WANDB_MODE", raising=False)
    (tmp_path / "wandb_dir").mkdir()
    return tmp_path / "wandb_dir"
