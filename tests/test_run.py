"""``python -m llftc_bench.run`` as a user runs it: subprocesses on the real scenes.

Determinism (two runs, one seed), resuming after SIGKILL and after SIGTERM (identical to an
uninterrupted run), videos, and bad input (each problem's message, exit status 2, no
traceback). The runs use ``configs/smoke.yaml`` with 2 epochs and 80-action episodes, so
that training episodes complete, the buffer fills and pi_theta learns: a resume that lost
learning state would change the numbers. Each subprocess takes about 5 to 10 s.
"""
from __future__ import annotations

import json
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import UNSTABLE, repo_env, stable  # noqa: F401  (shared by the run and trainer tests)

REPO = Path(__file__).resolve().parents[1]
#: a small run that learns: 20 steps (row 0: 6 tests; epoch 1: 2 x (train + 2 pi_theta tests); epoch 2 (the
#: last pass, eval.pass_rows): train + 2 pi_theta tests, train + 2 pi_theta + 2 llftc tests)
SMOKE2 = ["--config", "configs/smoke.yaml", "--epochs", "2", "--env.max-actions", "80", "--wandb", "disabled"]


def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "llftc_bench.run", *args], cwd=REPO, env=repo_env(),
                          capture_output=True, text=True, timeout=timeout)


def popen(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "llftc_bench.run", *args], cwd=REPO, env=repo_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_progress(proc: subprocess.Popen, results: Path, steps: int, timeout: float = 120) -> int:
    """Poll ``results`` until at least ``steps`` steps are done; returns the count seen."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        assert proc.poll() is None, f"the run ended early: {proc.communicate()}"
        try:
            done = json.loads(results.read_text())["progress"]["steps_done"]
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            done = 0
        if done >= steps:
            return done
        time.sleep(0.02)
    raise AssertionError(f"no progress to {steps} steps in {timeout} s")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Two uninterrupted runs of SMOKE2 into one folder (the second with --overwrite):
    (first results, second results, output folder, run folder, a copy of the first run folder)."""
    out = tmp_path_factory.mktemp("runs")
    first = cli(*SMOKE2, "--output", str(out))
    assert first.returncode == 0, first.stderr
    (run_dir,) = out.iterdir()
    a = json.loads((run_dir / "results.json").read_text())
    copy = tmp_path_factory.mktemp("finished") / run_dir.name
    shutil.copytree(run_dir, copy)
    second = cli(*SMOKE2, "--output", str(out), "--overwrite")
    assert second.returncode == 0, second.stderr
    b = json.loads((run_dir / "results.json").read_text())
    return a, b, out, run_dir, copy


def scalar_lines(run_dir: Path) -> dict[str, list[str]]:
    return {str(f.relative_to(run_dir)): f.read_text().splitlines() for f in (run_dir / "scalars").rglob("*.csv")}


def test_reference_run_learns(reference):
    """The comparisons below cover learning state: training episodes completed, filled the
    buffer and took gradient steps."""
    a = reference[0]
    assert a["status"] == "finished" and a["progress"] == {"steps_done": 20, "steps_total": 20}
    train = [e for e in a["episodes"] if e["phase"] == "train"]
    assert len(train) == 4 and sum(e["success"] for e in train) >= 2
    assert train[-1]["buffer_size"] > 0 and all(e["loss"] is not None for e in train[1:])


def test_same_seed_same_results(reference):
    a, b = reference[:2]
    assert stable(a) == stable(b)


def test_sigkill_then_resume_equals_uninterrupted(reference):
    a, _, out, run_dir, _ = reference
    shutil.rmtree(run_dir)  # else the poll could read the finished results.json of the last run
    proc = popen(*SMOKE2, "--output", str(out))
    done = wait_for_progress(proc, run_dir / "results.json", 8)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    killed = json.loads((run_dir / "results.json").read_text())
    assert killed["status"] == "running" and done <= killed["progress"]["steps_done"] < 20
    res = cli("--resume", str(run_dir))
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    resumed = json.loads((run_dir / "results.json").read_text())
    assert stable(resumed) == stable(a)
    # the episode logged after the last checkpoint of the killed run is not logged twice
    for name, lines in scalar_lines(run_dir).items():
        steps = [int(ln.split(",")[0]) for ln in lines]
        assert steps == sorted(set(steps)), name


def test_sigterm_stops_cleanly_then_resume_equals_uninterrupted(reference):
    a, _, out, run_dir, _ = reference
    shutil.rmtree(run_dir)  # else the poll could read the finished results.json of the last run
    proc = popen(*SMOKE2, "--output", str(out))
    wait_for_progress(proc, run_dir / "results.json", 4)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err
    assert f"python -m llftc_bench.run --resume {run_dir}" in err
    ckpt = torch.load(run_dir / "checkpoint.pt", weights_only=True)
    stopped = json.loads((run_dir / "results.json").read_text())
    assert ckpt["cursor"] == stopped["progress"]["steps_done"] == len(stopped["episodes"]) < 20
    res = cli("--resume", str(run_dir))
    assert res.returncode == 0, res.stderr
    assert stable(json.loads((run_dir / "results.json").read_text())) == stable(a)


def test_finished_run_is_not_overwritten(reference):
    copy = reference[4]
    before = (copy / "results.json").read_bytes()
    res = cli(*SMOKE2, "--output", str(copy.parent))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert f"{copy} already holds a finished run; pass --overwrite to replace it" in res.stderr
    assert (copy / "results.json").read_bytes() == before


@pytest.mark.parametrize("flags, expected", [
    (["--epochs", "3"], "changing epochs 2 -> 3"),
    (["--seed", "1"], "(seed 0); these flags make config"),
])
def test_resume_from_another_config_is_refused(reference, flags, expected):
    copy = reference[4]
    before = (copy / "results.json").read_bytes()
    res = cli("--resume", str(copy), *flags)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "A resume folder from another config cannot continue" in res.stderr
    assert expected in res.stderr
    assert (copy / "results.json").read_bytes() == before


def test_resume_of_a_finished_run_changes_nothing(reference):
    copy = reference[4]
    before = (copy / "results.json").read_bytes()
    res = cli("--resume", str(copy))
    assert res.returncode == 0 and "is a finished run; nothing to resume" in res.stderr
    assert (copy / "results.json").read_bytes() == before


@pytest.mark.slow
def test_video_records_the_test_episodes_and_changes_no_number(reference):
    import imageio.v2 as imageio

    a, _, out, run_dir, _ = reference
    res = cli(*SMOKE2, "--output", str(out), "--overwrite", "--video")
    assert res.returncode == 0, res.stderr
    v = json.loads((run_dir / "results.json").read_text())
    assert v["config"].pop("video") is True
    a = json.loads(json.dumps(a))
    assert a["config"].pop("video") is False
    assert stable(v) == stable(a)  # rendering does not touch the simulation
    llftc = [e for e in v["episodes"] if e["phase"] == "test" and e["policy"] == "llftc"]
    names = sorted(p.name for p in (run_dir / "videos").iterdir())
    assert names == sorted(f"{e['after_task']}-{e['scene']}-llftc.mp4" for e in llftc)
    first = llftc[0]
    frames = np.stack(imageio.mimread(run_dir / "videos" / f"0-{first['scene']}-llftc.mp4"))
    assert frames.shape == (first["actions"] + 1, 128, 128, 3)  # after the reset and after each action
    assert 20 < frames.mean() < 235 and frames.std() > 10  # an image of a room, not a blank frame


# ----------------------------------------------------------------------------- bad input

EGG = '{"object": "egg", "status": "PickUp"}'


#: (case, flags, messages): each case's flags and what its error must say ({tmp}: a folder
#: holding egg.json, broken.json and broken.yaml)
BAD_INPUT = [
    ("negative capacity", ["--buffer.capacity", "-1"],
     ["buffer.capacity = -1 (from flag --buffer.capacity): expected a finite number >= 1"]),
    ("negative memory strength", ["--gem.memory-strength", "-0.5"],
     ["gem.memory_strength = -0.5 (from flag --gem.memory-strength): expected a finite number >= 0"]),
    ("both at once", ["--buffer.capacity", "-1", "--gem.memory-strength", "-0.5"],
     ["2 config problems", "buffer.capacity = -1", "gem.memory_strength = -0.5"]),
    ("unknown scene", ["--scenes", "kitchen,attic"],
     ["scenes[1] = 'attic' (from flag --scenes): unknown scene; shipped scenes: ['dining', 'kitchen'"]),
    ("goal object the scene lacks", ["--tasks", "pickup_apple,{tmp}/egg.json"],
     ["tasks[1] = '{tmp}/egg.json'", "does not fit scene 'living'", "has no object 'egg'"]),
    ("malformed task JSON", ["--tasks", "pickup_apple,{tmp}/broken.json"],
     ["tasks[1] = '{tmp}/broken.json'", "not valid JSON"]),
    ("malformed scene YAML", ["--scenes", "kitchen,{tmp}/broken.yaml"],
     ["scenes[1] = '{tmp}/broken.yaml'", "not valid YAML"]),
    ("unknown method", ["--method", "gemm"],
     ["method = 'gemm' (from flag --method): expected one of ", "or module.path:ClassName", "did you mean 'gem'?"]),
    ("resume folder that is no run", ["--resume", "{tmp}"], ["holds no results.json: not a run folder"]),
]


@pytest.fixture(scope="module")
def bad_runs(tmp_path_factory):
    """Every BAD_INPUT case run at once (they only validate: a few seconds each):
    case -> (folder, exit status, stderr)."""
    procs = {}
    for case, flags, _ in BAD_INPUT:
        tmp = tmp_path_factory.mktemp("bad")
        (tmp / "egg.json").write_text(EGG)
        (tmp / "broken.json").write_text('{"object": "apple", "status": ')
        (tmp / "broken.yaml").write_text("name: broken\nroom: [5, 4\nfurniture:\n")
        procs[case] = tmp, popen("--config", "configs/smoke.yaml", "--output", str(tmp / "runs"),
                                 *[f.format(tmp=tmp) for f in flags])
    out = {}
    for case, (tmp, proc) in procs.items():
        _, err = proc.communicate(timeout=300)
        out[case] = tmp, proc.returncode, err
    return out


@pytest.mark.parametrize("case, flags, messages", BAD_INPUT, ids=[c[0] for c in BAD_INPUT])
def test_bad_input_is_reported_without_traceback(bad_runs, case, flags, messages):
    tmp, rc, err = bad_runs[case]
    assert rc == 2, (case, err)
    assert "Traceback" not in err, case
    assert err.startswith("error: "), err
    for m in messages:
        assert m.format(tmp=tmp) in err, (case, err)
    assert not (tmp / "runs").exists()  # refused before anything was built or written


def test_stable_drops_the_unstable_keys():
    """Sanity of this file's helper: ``stable`` drops the unstable keys at any depth."""
    x = {"wall_time_s": 1, "a": [{"wall_time": 2, "b": np.int64(3).item()}], "peak_rss_mb": 4}
    assert stable(x) == {"a": [{"b": 3}]}


def test_test_budget_and_pi_theta_alone(tmp_path):
    """eval.max_actions caps the test episodes only (a failure counts it), and side_rows none
    tests pi_theta alone: smoke with 30-action training episodes and a 7-action test budget."""
    from llftc_bench.cli import run as run_cli
    rc = run_cli.main(["--config", "configs/smoke.yaml", "--eval.max-actions", "7", "--eval.side-rows", "none",
                       "--output", str(tmp_path), "--run-name", "b"])
    assert rc == 0
    res = json.loads((tmp_path / "b" / "results.json").read_text())
    tests = [e for e in res["episodes"] if e["phase"] == "test"]
    train = [e for e in res["episodes"] if e["phase"] == "train"]
    assert {e["policy"] for e in tests} == {"pi_theta"} and len(tests) == 3 * 2  # rows 0, 1, 2 x 2 tasks
    assert all(e["actions"] <= 7 for e in tests) and any(e["actions"] == 7 and not e["success"] for e in tests)
    assert any(e["actions"] > 7 for e in train)
    A = res["matrices"]["actions"]
    R = res["matrices"]["success"]
    assert all(a == 7 for row_a, row_r in zip(A, R, strict=True) for a, r in zip(row_a, row_r, strict=True) if r == 0)


def test_buffer_stats_count_what_the_memory_was_offered_and_kept(reference, tmp_path):
    """A real run under a binding budget (10 entries, reservoir) and the reference run (300, never full)."""
    def train_of(r):
        return [e for e in r["episodes"] if e["phase"] == "train"]

    a = reference[0]
    stats = a["buffer_stats"]
    assert stats["kept"] == stats["offered"] and sum(stats["kept"]) == train_of(a)[-1]["buffer_size"] <= 300
    res = cli(*SMOKE2, "--method", "er", "--buffer.capacity", "10", "--buffer.selection", "reservoir",
              "--output", str(tmp_path))
    assert res.returncode == 0, res.stderr
    (run_dir,) = tmp_path.iterdir()
    r = json.loads((run_dir / "results.json").read_text())
    offered, kept = r["buffer_stats"]["offered"], r["buffer_stats"]["kept"]
    assert r["config"]["buffer"]["selection"] == "reservoir" and len(offered) == len(kept) == 2
    assert sum(offered) > 10 and sum(kept) == 10 == train_of(r)[-1]["buffer_size"]
    assert all(0 <= k <= o for k, o in zip(kept, offered, strict=True))
    for task in (0, 1):   # a task no training episode completed offered nothing
        done = any(e["success"] for e in train_of(r) if e["task"] == task)
        assert (offered[task] > 0) == done


def test_an_exploding_loss_stops_the_run_as_diverged(tmp_path):
    """The real smoke run at lr 1000: finite losses that explode (about 5e11 at the second step of the
    first update with entries) stop it at the bound (policy.max_loss, 1e6) with exit status 3."""
    res = cli("--config", "configs/smoke.yaml", "--method", "finetune", "--policy.lr", "1000",
              "--output", str(tmp_path))
    assert res.returncode == 3, res.stderr
    (run_dir,) = tmp_path.iterdir()
    (line,) = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert re.fullmatch(
        r"error: training diverged: method 'finetune', task 1 = living, training episode 1, update 0 \(step 1 of "
        r"2\): loss (\S+) is above policy\.max_loss = 1e\+06; " + re.escape(str(run_dir / "results.json")) +
        r" says status 'diverged' \(9 steps done\), checkpoint .*\(\d+ steps\) kept\. Fix: lower --policy\.lr "
        r"\(now 1000\.0\) or the method's penalty weight and start a new run", line), line
    r = json.loads((run_dir / "results.json").read_text())
    d = r["divergence"]
    assert r["status"] == "diverged" and r["progress"]["steps_done"] == 9 == len(r["episodes"]) == d["steps_done"]
    assert (d["task"], d["scene"], d["update"], d["step"], d["bound"]) == (1, "living", 0, 1, 1e6)
    assert d["loss"] > 1e6 and f"loss {d['loss']:.4g} is above" in line
    assert (run_dir / "checkpoint.pt").is_file()
    train = [e for e in r["episodes"] if e["phase"] == "train"]
    assert all(e["loss"] is None or e["loss"] <= 1e6 for e in train)   # every step kept before it is under the bound
