"""Shared fixtures. Scenes are real ManiSkill scenes (CPU PhysX); building one takes
about 0.3 s, so tests that only read a scene share one per (scene, backend). The smoke sweep
(4 real runs) is run once per test session for the files that only read it; so is the Ray
sweep with a run killed mid-way and relaunched (a Ray instance and 5 runs), which
test_compare.py (Ray gives the local launcher's leaderboard and runs) and test_safety.py (a
killed run resumes to the uninterrupted leaderboard) both read: one Ray sweep instead of two."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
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


def _run_processes(run_dir: Path) -> list[int]:
    """pids of ``llftc_bench.run`` processes writing ``run_dir`` (``--output`` its parent,
    ``--run-name`` its name; from /proc): another test's sweep of the same runs elsewhere is
    not touched."""
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                argv = (d / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if (b"llftc_bench.run" in argv and run_dir.name.encode() in argv
                    and str(run_dir.parent).encode() in argv):
                pids.append(int(d.name))
    return pids


def kill_a_run_mid_sweep(runs: Path, args: tuple[str, ...]) -> tuple[str, str]:
    """``python -m llftc_bench.compare *args`` (writing ``runs``) with the first run caught
    between its second and its last step SIGKILLed: (the victim's name, compare's stdout).
    Checks that the sweep reports that run failed (exit status 1, ``-9``) and leaves it
    resumable (status running). A Ray sweep that exits 2 before any run (no local Ray
    instance starts) raises :class:`RaySkip`."""
    sweep = subprocess.Popen([sys.executable, "-m", "llftc_bench.compare", *args], cwd=REPO, env=repo_env(),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline, victim = time.monotonic() + 240, None
    try:
        while victim is None and time.monotonic() < deadline:
            if sweep.poll() is not None:
                stdout, stderr = sweep.communicate()
                if "ray" in args and sweep.returncode == 2:
                    raise RaySkip(f"a local Ray instance cannot start here: {stderr.strip()[-300:]}")
                raise AssertionError(stdout + stderr)
            for run_dir in runs.glob("*") if runs.is_dir() else []:
                try:
                    res = json.loads((run_dir / "results.json").read_text())
                except (FileNotFoundError, json.JSONDecodeError):
                    continue
                if res["status"] == "running" and 2 <= res["progress"]["steps_done"] < res["progress"]["steps_total"]:
                    pids = _run_processes(run_dir)
                    if pids:
                        for pid in pids:
                            os.kill(pid, signal.SIGKILL)
                        victim = run_dir.name
                        break
            time.sleep(0.02)
        assert victim is not None, "no run was caught mid-way"
        stdout, _ = sweep.communicate(timeout=300)
    finally:
        if sweep.poll() is None:
            sweep.kill()
            sweep.communicate()
    assert sweep.returncode == 1, stdout
    assert f"FAILED  {victim}: exit status -9" in stdout, stdout
    assert json.loads((runs / victim / "results.json").read_text())["status"] == "running"
    return victim, stdout


class RaySkip(Exception):
    """No local Ray instance starts on this machine (the tests that need one skip)."""


@pytest.fixture(scope="session")
def ray_killed_sweep(tmp_path_factory, worker_id) -> dict:
    """``python -m llftc_bench.compare baselines/smoke.yaml --launcher ray --workers 2`` with
    one run SIGKILLed mid-way (:func:`kill_a_run_mid_sweep`), then the same command again (it
    resumes that run), once per test session like ``smoke_sweep``: ``runs`` and ``lb`` (the
    runs and leaderboard folders), ``victim`` (the killed run's name), ``first`` and
    ``relaunch`` (the two commands' stdout). Skips where the ray extra is not installed or
    no local Ray instance starts (the reason shared with the waiting workers). Read only."""
    pytest.importorskip("ray", reason="the ray extra is not installed: pip install -e '.[ray]'")
    shared = tmp_path_factory.mktemp("ray_sweep") if worker_id == "master" else \
        tmp_path_factory.getbasetemp().parent / "ray_sweep"
    shared.mkdir(exist_ok=True)
    done, skipped = shared / "done.json", shared / "skipped.txt"
    runs = shared / "runs"
    args = (str(REPO / "baselines" / "smoke.yaml"), "--launcher", "ray", "--workers", "2", "--output", str(runs),
            "--leaderboard-out", str(shared / "lb"))
    with FileLock(str(shared / "lock")):
        if not done.exists() and not skipped.exists():
            try:
                victim, first = kill_a_run_mid_sweep(runs, args)
            except RaySkip as e:
                skipped.write_text(str(e))
            else:
                p = subprocess.run([sys.executable, "-m", "llftc_bench.compare", *args], cwd=REPO, env=repo_env(),
                                   capture_output=True, text=True, timeout=600)
                assert p.returncode == 0, p.stdout + p.stderr
                done.write_text(json.dumps({"victim": victim, "first": first, "relaunch": p.stdout}))
    if skipped.exists():
        pytest.skip(skipped.read_text())
    return {"runs": runs, "lb": shared / "lb", **json.loads(done.read_text())}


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
