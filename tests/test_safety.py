"""Run folders from elsewhere are safe to resume, and faults during writing lose nothing.

On the real CLI (subprocesses, and in-process ``run.main`` where a write is made to fail):

- a crafted checkpoint whose pickled payload would create a file is refused by ``--resume``
  (exit status 2, one short message naming the file), the file is never created and the
  folder is byte for byte as it was; so are a truncated, an empty, a foreign checkpoint
  (a plain ``torch.save`` of weights, a text file), one of another config, an inconsistent
  one, a missing one and a result file nested too deep;
- a write that fails stops the run with exit status 4 and one line naming the file, leaves
  no temporary file, keeps the previous checkpoint loadable (``weights_only=True``), and
  ``--resume`` ends with the results of an uninterrupted run: on a real full filesystem (a
  small tmpfs, remounted bigger before the resume; skipped where mounting is refused), and
  with ENOSPC injected in the write of ``checkpoint.pt`` or the rename of ``results.json``;
- one writer per run folder: a second run or resume into a folder a live run holds is
  refused (exit status 2, naming the holder's pid) and changes nothing; after the holder is
  SIGKILLed, a resume succeeds and ends with the uninterrupted run's results;
- a sweep whose run process is SIGKILLed mid-run, then relaunched, ends with the leaderboard
  of an uninterrupted sweep (local launcher, and Ray where a local instance starts).

The reference for every "same results" check is an uninterrupted run of the same config
(runs are seeded: equal results are the independent reference), compared without wall
times and memory (``stable``).
"""
from __future__ import annotations

import csv
import errno
import hashlib
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from conftest import HEAVY, kill_a_run_mid_sweep, repo_env, stable

from llftc_bench.cli import run as run_cli

REPO = Path(__file__).resolve().parents[1]
#: a small run that learns (20 steps), as in test_run.py: a resume that lost state would change numbers
SMOKE2 = ["--config", "configs/smoke.yaml", "--epochs", "2", "--env.max-actions", "80", "--wandb", "disabled"]
SWEEP = REPO / "baselines" / "smoke.yaml"
MACHINE_COLUMNS = ("wall_time_s", "peak_rss_mb")
MAX_LINES = 12


def popen(module: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", f"llftc_bench.{module}", *args], cwd=REPO, env=repo_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def cli(module: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", f"llftc_bench.{module}", *args], cwd=REPO, env=repo_env(),
                          capture_output=True, text=True, timeout=timeout)


def digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def results(run_dir: Path) -> dict:
    return json.loads((run_dir / "results.json").read_text())


def progress(run_dir: Path) -> int:
    try:
        return results(run_dir)["progress"]["steps_done"]
    except (FileNotFoundError, json.JSONDecodeError, KeyError):
        return 0


def wait_for_progress(proc: subprocess.Popen, run_dir: Path, steps: int, timeout: float = 120) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        assert proc.poll() is None, f"the run ended early: {proc.communicate()}"
        if (done := progress(run_dir)) >= steps:
            return done
        time.sleep(0.02)
    raise AssertionError(f"no progress to {steps} steps in {timeout} s")


def short_refusal(p: subprocess.CompletedProcess | tuple[int, str], status: int = 2) -> str:
    rc, err = (p.returncode, p.stderr) if isinstance(p, subprocess.CompletedProcess) else p
    assert rc == status, (rc, err)
    assert "Traceback" not in err, err
    assert len(err.strip().splitlines()) <= MAX_LINES, err
    return err


class Payload:
    """Pickles as a call of ``Path.touch(marker)``: code that runs if the file is unpickled."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (pathlib.Path.touch, (pathlib.Path(self.marker),))


# ----------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted SMOKE2 run: (output folder, run folder, its results)."""
    out = tmp_path_factory.mktemp("ref")
    p = cli("run", *SMOKE2, "--output", str(out), "--run-name", "r")
    assert p.returncode == 0, p.stderr
    return out, out / "r", results(out / "r")


# ----------------------------------------------------------------------------- nothing executable is loaded


def test_checkpoint_is_plain_data(reference):
    """Every value of a real checkpoint (gem: net, Adam/SGD state, generators, GEM's
    memories, the TorchRL buffer's entries, the episode records) is a tensor or plain
    data, and ``weights_only=True`` loads it."""
    state = torch.load(reference[1] / "checkpoint.pt", weights_only=True)

    def walk(x, where):
        if isinstance(x, dict):
            for k, v in x.items():
                assert type(k) in (str, int), where
                walk(v, f"{where}.{k}")
        elif isinstance(x, list | tuple):
            for i, v in enumerate(x):
                walk(v, f"{where}[{i}]")
        else:
            assert x is None or type(x) in (bool, int, float, str, torch.Tensor), (where, type(x))

    walk(state, "checkpoint")
    assert state["format"] == "llftc_bench checkpoint 1" and state["cursor"] == state["schedule_len"] == 20
    assert state["method"]["generator"].dtype == torch.uint8  # the torch.Generator state, a ByteTensor


def _crafted(state: dict, marker: Path) -> dict:
    return {**state, "method": {**state["method"], "extra": Payload(marker)}}


@pytest.fixture(scope="module")
def refusals(reference, tmp_path_factory):
    """Copies of the finished run with a bad checkpoint.pt (or results.json) each, resumed
    side by side: {case: (exit status, stderr, digest before, digest after, folder)}."""
    _, run_dir, _ = reference
    root = tmp_path_factory.mktemp("refuse")
    state = torch.load(run_dir / "checkpoint.pt", weights_only=True)
    good = (run_dir / "checkpoint.pt").read_bytes()
    marker = root / "payload-ran"

    def crafted(p: Path):
        torch.save(_crafted(state, marker), p)

    def foreign_weights(p: Path):
        torch.save({"weight": torch.zeros(3, 3), "bias": torch.zeros(3)}, p)

    def other_config(p: Path):
        torch.save({**state, "config_hash": "0123456789ab"}, p)

    def inconsistent(p: Path):
        torch.save({**state, "cursor": state["schedule_len"] + 5}, p)

    def not_plain(p: Path):  # allowed by weights_only (a torch.Size), but not what a checkpoint holds
        torch.save({**state, "buffer": {**state["buffer"], "entries": torch.Size([3])}}, p)

    cases = {
        "crafted pickle payload": crafted,
        "truncated": lambda p: p.write_bytes(good[: len(good) // 2]),
        "empty": lambda p: p.write_bytes(b""),
        "a text file": lambda p: p.write_text("checkpoint\n"),
        "foreign weights": foreign_weights,
        "another config": other_config,
        "inconsistent cursor": inconsistent,
        "not plain data": not_plain,
        "missing": lambda p: p.unlink(),
        "results nested too deep": lambda p: (p.parent / "results.json").write_text("[" * 100_000 + "]" * 100_000),
    }
    folders = {}
    for case, make in cases.items():
        folder = root / case.replace(" ", "_")
        shutil.copytree(run_dir, folder)
        make(folder / "checkpoint.pt")
        folders[case] = folder, digest(folder)
    procs = {case: popen("run", "--resume", str(folder)) for case, (folder, _) in folders.items()}
    out = {}
    for case, proc in procs.items():
        _, err = proc.communicate(timeout=300)
        folder, before = folders[case]
        out[case] = proc.returncode, err, before, digest(folder), folder
    return out, marker, state


@pytest.mark.slow
def test_the_crafted_payload_is_live(refusals, tmp_path):
    """The payload does run when unpickled without weights_only: the refusal below is not vacuous."""
    _, _, state = refusals
    marker = tmp_path / "ran"
    torch.save(_crafted(state, marker), tmp_path / "c.pt")
    torch.load(tmp_path / "c.pt", weights_only=False)
    assert marker.exists()


REFUSED = {
    "crafted pickle payload": ["refused", "pickled object", "nothing of it ran"],
    "truncated": ["truncated or not a checkpoint"],
    "empty": ["is empty (0 bytes)"],
    "a text file": ["not a torch.save archive"],
    "foreign weights": ["not a checkpoint of llftc_bench", "lacks"],
    "another config": ["checkpoint of config 0123456789ab", "not of one run"],
    "inconsistent cursor": ["is inconsistent"],
    "not plain data": ["not plain data"],
    "missing": ["does not exist"],
    "results nested too deep": ["nests too deep"],
}


@pytest.mark.parametrize("case", list(REFUSED))
def test_bad_checkpoint_is_refused_and_changes_nothing(refusals, case):
    out, marker, _ = refusals
    rc, err, before, after, folder = out[case]
    err = short_refusal((rc, err))
    file = folder / ("results.json" if case.startswith("results") else "checkpoint.pt")
    assert str(file) in err, err
    for fragment in REFUSED[case]:
        assert fragment in err, (case, err)
    assert after == before
    assert not marker.exists()


def test_a_refused_resume_imports_torch_alone(refusals):
    """Reading a checkpoint needs torch, not the trainer's simulator: a resume refused for its
    checkpoint has imported none of TorchRL, TensorDict, SAPIEN and ManiSkill."""
    out, _, _ = refusals
    folder = out["a text file"][4]
    code = ("import sys\nfrom llftc_bench.cli.run import main\n"
            f"rc = main(['--resume', {str(folder)!r}])\n"
            f"print(rc, sorted(m for m in {HEAVY!r} if m in sys.modules))\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=repo_env(), capture_output=True, text=True,
                          timeout=120)
    assert proc.stdout.strip().split("\n")[-1] == "2 ['torch']", proc.stdout + proc.stderr
    assert "not a torch.save archive" in proc.stderr, proc.stderr


# ----------------------------------------------------------------------------- writes survive faults


class _HalfWritten:
    """A file whose first ``write`` stores some bytes, then fails as a full disk does: an
    OSError with the errno and no file name."""

    def __init__(self, f):
        self.f = f

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.f.close()

    def write(self, data):
        self.f.write(bytes(data[:64]))
        self.f.flush()
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_full_disk_at_checkpoint_write_stops_with_4_then_resume_gives_the_same_results(
        reference, monkeypatch, capsys):
    """ENOSPC in the middle of writing checkpoint.pt (after some bytes; the same fault on a
    real full filesystem: test_real_full_disk_...): exit status 4, one line naming the file,
    the previous checkpoint and results stay, no temporary file is left; the resume equals
    the uninterrupted run."""
    from llftc_bench.outputs import checkpoint as ckpt_module

    out, run_dir, ref = reference
    fresh = out / "fault-save"
    calls = []

    def failing_open(file, mode="r", *a, **k):
        f = open(file, mode, *a, **k)
        if str(file).endswith("checkpoint.pt.tmp"):
            calls.append(file)
            if len(calls) == 7:
                return _HalfWritten(f)
        return f

    monkeypatch.setattr(ckpt_module, "open", failing_open, raising=False)
    rc = run_cli.main([*SMOKE2, "--output", str(out), "--run-name", fresh.name])
    err = capsys.readouterr().err
    assert rc == run_cli.EXIT_WRITE_FAILED == 4, err
    (line,) = [ln for ln in err.splitlines() if "error" in ln]
    assert f"error: writing {fresh / 'checkpoint.pt'} failed after step 7 of 20: No space left on device" in line
    assert f"--resume {fresh}" in line and "holds 6 of 20 steps and is intact" in line
    assert sorted(p.name for p in fresh.glob("*.tmp")) == []
    assert torch.load(fresh / "checkpoint.pt", weights_only=True)["cursor"] == 6
    assert results(fresh)["progress"]["steps_done"] == 6
    monkeypatch.delattr(ckpt_module, "open")
    assert run_cli.main(["--resume", str(fresh)]) == 0
    got = results(fresh)
    assert got["run"] == fresh.name
    assert stable({**got, "run": "r", "config": {**got["config"], "run_name": "r"}}) == stable(ref)


@pytest.mark.parametrize("at", [9, 20])
def test_failed_rename_of_results_in_a_subprocess_then_resume_gives_the_same_results(reference, at):
    """The real CLI in a subprocess whose ``os.replace`` fails (ENOSPC) at the ``at``-th rename
    of results.json (of 20: mid-run, and the last step's): checkpoint.pt is one step ahead of
    results.json; exit status 4; the resume reads both and ends with the uninterrupted run's
    results (after the last step's, its checkpoint is finished and its results file is not)."""
    out, run_dir, ref = reference
    name = f"fault-rename-{at}"
    script = (
        "import errno, os, sys\n"
        "from llftc_bench.cli import run\n"
        "real, n = os.replace, [0]\n"
        "def replace(src, dst, *a, **k):\n"
        "    if str(dst).endswith('results.json'):\n"
        "        n[0] += 1\n"
        f"        if n[0] == {at}:\n"
        "            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(dst))\n"
        "    return real(src, dst, *a, **k)\n"
        "os.replace = replace\n"
        "sys.exit(run.main(sys.argv[1:]))\n")
    p = subprocess.run([sys.executable, "-c", script, *SMOKE2, "--output", str(out), "--run-name", name],
                       cwd=REPO, env=repo_env(), capture_output=True, text=True, timeout=300)
    err = short_refusal(p, status=4)
    assert "No space left on device" in err and "results.json" in err
    assert torch.load(out / name / "checkpoint.pt", weights_only=True)["cursor"] == at
    assert results(out / name)["progress"]["steps_done"] == at - 1
    assert not list((out / name).glob("*.tmp"))
    r = cli("run", "--resume", str(out / name))
    assert r.returncode == 0, r.stderr
    got = results(out / name)
    assert stable({**got, "run": "r", "config": {**got["config"], "run_name": "r"}}) == stable(ref)


#: a tmpfs that holds the smoke run's logs (about 40 small CSV files, a page each) and one
#: checkpoint once the buffer holds episodes (about 167 kB from step 7 on, 61 kB before), but
#: not two: the checkpoint after step 8, written beside the one of step 7, fills it part-way
FULL_DISK = "400k"


def _mount_tmpfs(where: Path, size: str) -> None:
    try:
        p = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                           capture_output=True, text=True, timeout=30)
    except FileNotFoundError:
        pytest.skip("no `mount` command: the full-disk test needs a real small filesystem (a tmpfs)")
    if p.returncode != 0:
        pytest.skip(f"mounting a tmpfs at {where} was refused ({p.stderr.strip() or p.returncode}): the "
                    "full-disk test needs root or CAP_SYS_ADMIN")


def test_real_full_disk_stops_with_4_then_resume_after_freeing_space_gives_the_same_results(reference, tmp_path):
    """A run on a tmpfs too small for its checkpoints: torch's archive of checkpoint.pt fails
    part-way with ENOSPC; the run stops with exit status 4 and one line naming the file, no
    traceback, no temporary file; the previous checkpoint and results stay; after the
    filesystem is remounted bigger, ``--resume`` ends with the uninterrupted run's results."""
    ref = reference[2]
    disk = tmp_path / "disk"
    disk.mkdir()
    _mount_tmpfs(disk, FULL_DISK)
    run_dir = disk / "r"
    try:
        p = cli("run", *SMOKE2, "--output", str(disk), "--run-name", "r")
        err = short_refusal(p, status=run_cli.EXIT_WRITE_FAILED)
        (line,) = [ln for ln in err.splitlines() if "error" in ln]
        assert f"error: writing {run_dir / 'checkpoint.pt'} failed" in line and "No space left on device" in line
        assert f"`python -m llftc_bench.run --resume {run_dir}`" in line
        assert sorted(p.name for p in run_dir.glob("*.tmp")) == []
        kept = torch.load(run_dir / "checkpoint.pt", weights_only=True)["cursor"]
        assert 0 < kept < 20 and f"holds {kept} of 20 steps and is intact" in line
        assert results(run_dir)["progress"]["steps_done"] == kept
        subprocess.run(["mount", "-o", "remount,size=64m", str(disk)], check=True, timeout=30)
        r = cli("run", "--resume", str(run_dir))
        assert r.returncode == 0, r.stderr
        got = results(run_dir)
    finally:
        if subprocess.run(["umount", str(disk)], capture_output=True, timeout=30).returncode != 0:
            subprocess.run(["umount", "-l", str(disk)], timeout=30)
    assert got["matrices"] == ref["matrices"]
    same = {**got, "run": ref["run"], "config": {**got["config"], "run_name": ref["config"]["run_name"],
                                                  "output": ref["config"]["output"]}}
    assert stable(same) == stable(ref)


def test_write_results_on_a_real_full_disk_keeps_the_previous_file(reference, tmp_path):
    """``write_results`` on a tmpfs with room for one result file, not two: OSError with
    ENOSPC naming the file, no temporary file, the previous file byte for byte."""
    from llftc_bench.protocol.results import read_results, write_results

    res = read_results(reference[1])
    size = len((reference[1] / "results.json").read_bytes())
    disk = tmp_path / "disk"
    disk.mkdir()
    _mount_tmpfs(disk, f"{(size // 4096 + 1) * 4 + 4}k")  # the pages of one file and one more
    try:
        write_results(disk / "results.json", res)
        before = (disk / "results.json").read_bytes()
        with pytest.raises(OSError) as e:
            write_results(disk / "results.json", res)
        assert e.value.errno == errno.ENOSPC and e.value.filename == str(disk / "results.json")
        assert sorted(p.name for p in disk.iterdir()) == ["results.json"]
        assert (disk / "results.json").read_bytes() == before
    finally:
        if subprocess.run(["umount", str(disk)], capture_output=True, timeout=30).returncode != 0:
            subprocess.run(["umount", "-l", str(disk)], timeout=30)


# ----------------------------------------------------------------------------- one writer per run folder


def test_a_live_run_holds_its_folder_and_a_sigkill_frees_it(reference):
    out, _, ref = reference
    name = "held"
    run_dir = out / name
    first = popen("run", *SMOKE2, "--output", str(out), "--run-name", name)
    try:
        wait_for_progress(first, run_dir, 3)
        first.send_signal(signal.SIGSTOP)  # frozen: the folder cannot change under the comparison
        before = digest(run_dir)
        assert (run_dir / "run.lock").read_text().strip() == str(first.pid)
        attempts = [cli("run", "--resume", str(run_dir)),
                    cli("run", *SMOKE2, "--output", str(out), "--run-name", name, "--overwrite")]
        for p in attempts:
            err = short_refusal(p)
            assert f"{run_dir} is in use by another live run (pid {first.pid}" in err, err
        assert digest(run_dir) == before
        first.send_signal(signal.SIGKILL)
        first.communicate(timeout=60)
    finally:
        if first.poll() is None:
            first.kill()
            first.communicate()
    assert first.returncode == -signal.SIGKILL
    p = cli("run", "--resume", str(run_dir))
    assert p.returncode == 0, p.stderr
    got = results(run_dir)
    assert stable({**got, "run": "r", "config": {**got["config"], "run_name": "r"}}) == stable(ref)


# ----------------------------------------------------------------------------- sweeps survive their workers


def leaderboard(folder: Path) -> dict[str, dict[str, str]]:
    with (folder / "results.csv").open() as fh:
        return {r["config_hash"]: {k: v for k, v in r.items() if not k.startswith(MACHINE_COLUMNS)}
                for r in csv.DictReader(fh)}


@pytest.fixture(scope="module")
def uninterrupted_sweep(smoke_sweep):
    """The leaderboard of ``SWEEP`` run whole, 2 workers (conftest's ``smoke_sweep``)."""
    return leaderboard(smoke_sweep[1])


def _relaunch(p: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    """Checks the relaunch ``p`` of a 4-run sweep with one run killed mid-way."""
    assert p.returncode == 0, p.stdout + p.stderr
    assert "3 finished (skipped), 0 new, 1 to resume, 0 to restart" in p.stdout, p.stdout
    return p


@pytest.mark.slow
def test_local_sweep_with_a_killed_run_relaunched_gives_the_same_leaderboard(uninterrupted_sweep, tmp_path):
    runs = tmp_path / "runs"
    args = (str(SWEEP), "--launcher", "local", "--workers", "1", "--output", str(runs),
            "--leaderboard-out", str(tmp_path / "lb"))
    victim, _ = kill_a_run_mid_sweep(runs, args)
    _relaunch(cli("compare", *args, timeout=300))
    assert "--resume " + str(runs / victim) in (runs / victim / "log.txt").read_text()
    assert leaderboard(tmp_path / "lb") == uninterrupted_sweep


@pytest.mark.slow
def test_ray_sweep_with_a_killed_run_relaunched_gives_the_same_leaderboard(uninterrupted_sweep, ray_killed_sweep):
    """conftest's ``ray_killed_sweep`` (2 workers; checked there: the first sweep exits 1
    reporting the run's ``-9`` and leaves its folder running, the relaunch exits 0), shared
    with test_compare.py."""
    sweep = ray_killed_sweep
    assert "3 finished (skipped), 0 new, 1 to resume, 0 to restart" in sweep["relaunch"], sweep["relaunch"]
    assert "--resume " + str(sweep["runs"] / sweep["victim"]) in (sweep["runs"] / sweep["victim"] / "log.txt").read_text()
    assert leaderboard(sweep["lb"]) == uninterrupted_sweep
