"""The sweep runner on real smoke runs (baselines/smoke.yaml: 4 runs of configs/smoke.yaml).

Numbers checked: the grid sizes (9 methods x 5 seeds x 1 order x 1 protocol = 45 reference
runs; 10 x 5 x 2 x 1 = 100 per suite; 2 x 1 x 2 x 1 = 4 smoke runs), run names equal to what
``python -m llftc_bench.run`` gives by default, and the leaderboard rows of the Ray
launcher, of an interrupted-then-resumed run and of restarted runs equal to those of the
local launcher's uninterrupted runs (every column but wall time and peak memory, which
measure the machine). Runs are seeded, so equal rows are the independent reference.
"""

from __future__ import annotations

import csv
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import repo_env

from llftc_bench.cli import compare
from llftc_bench.experiments.drive import plan
from llftc_bench.experiments.sweep import SweepError, expand, load_sweep

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "baselines" / "smoke.yaml"
REFERENCE = REPO / "baselines" / "reference.yaml"
MACHINE_COLUMNS = ("wall_time_s", "peak_rss_mb")  # measure the machine, not the method


def sweep(*args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    """``python -m llftc_bench.compare`` in a subprocess, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "llftc_bench.compare", *args],
        cwd=REPO,
        env=repo_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def rows(leaderboard_dir: Path) -> dict[str, dict[str, str]]:
    """results.csv rows by config hash, without the machine-dependent columns."""
    with (leaderboard_dir / "results.csv").open() as fh:
        out = {}
        for r in csv.DictReader(fh):
            out[r["config_hash"]] = {k: v for k, v in r.items() if not k.startswith(MACHINE_COLUMNS)}
        return out


def result(run_dir: Path) -> dict:
    return json.loads((run_dir / "results.json").read_text())


def set_status(run_dir: Path, status: str) -> None:
    res = result(run_dir)
    res["status"] = status
    (run_dir / "results.json").write_text(json.dumps(res))


@pytest.fixture(scope="module")
def smoke_specs():
    return expand(load_sweep(SMOKE))


@pytest.fixture(scope="module")
def local_sweep(smoke_sweep):
    """The 4 smoke runs with the local launcher, 2 workers (conftest's ``smoke_sweep``): (runs folder,
    leaderboard folder); read only."""
    runs, lb, stdout = smoke_sweep
    assert "sweep wall time:" in stdout and "launcher local, 2 worker(s)" in stdout, stdout
    return runs, lb


# ----------------------------------------------------------------------------- expansion


#: the contenders of the budget suite's memory axis (docs/suites.md): compared there only
BUDGET_AXIS = {"derpp", "gdumb", "lwf"}


def test_reference_grid_covers_every_method():
    from llftc_bench.protocol.plan import method_names

    s = load_sweep(REFERENCE)
    assert set(s.methods) == set(method_names()) - {"single"} - BUDGET_AXIS  # single: in the suites' sweeps
    runs = expand(s)
    # 9 methods x 5 seeds x 1 task order (the reversed one is commented out for time) x the preset's cyclic
    assert len(runs) == (len(method_names()) - 1 - len(BUDGET_AXIS)) * 5 * 1 * 1 == 45
    assert len({r.name for r in runs}) == 45
    assert {(r.protocol, r.order) for r in runs} == {("cyclic", "default")}
    # seed-major: every method of seed 0 comes before any of seed 1 (a part-way sweep pairs them)
    assert [(r.seed, r.method) for r in runs[:10]] == [(0, m) for m in s.methods] + [(1, s.methods[0])]


@pytest.mark.parametrize("suite", ["paper", "paper_learns", "rooms", "goals", "long"])
def test_each_suites_grid_is_every_method_5_seeds_2_orders(suite):
    from llftc_bench.protocol.plan import method_names

    s = load_sweep(REPO / "baselines" / f"{suite}.yaml")
    assert s.suite == suite and s.preset == REPO / "configs" / "suites" / f"{suite}.yaml"
    assert set(s.methods) == set(method_names()) - BUDGET_AXIS and len(s.seeds) >= 5
    runs = expand(s)
    assert len(runs) == (len(method_names()) - len(BUDGET_AXIS)) * 5 * 2 == 100 and len({r.name for r in runs}) == 100
    assert {r.order for r in runs} == {"default", "reversed"}


def test_smoke_names_are_the_runners_defaults(smoke_specs):
    from llftc_bench.cli.run import run_name
    from llftc_bench.config import parse_cli

    assert len(smoke_specs) == 4
    by_hand = parse_cli(["--config", "configs/smoke.yaml", "--method", "gem", "--scenes", "living,kitchen"])
    gem_reversed = next(r for r in smoke_specs if r.method == "gem" and r.order == "reversed")
    assert gem_reversed.name == run_name(by_hand)


def test_bad_sweep_lists_every_problem(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(
        "preset: configs/nope.yaml\nmethods: []\nseeds: [0, 0]\nprotocols: [cyclic]\n"
        "orders: {a: {scenes: [kitchen], tasks: [x, y]}}\nflags: {seed: 3}\nextra: 1\nsuite: kitchens\n"
    )
    with pytest.raises(SweepError) as e:
        load_sweep(f)
    text = str(e.value)
    for needle in (
        "unknown key 'extra'",
        "preset = 'configs/nope.yaml'",
        "methods = []",
        "seeds = [0, 0]",
        "orders.a.tasks",
        "flags.seed",
        "suite = 'kitchens': expected one of ['paper', 'paper_learns', 'rooms', 'goals', 'long', 'budget']",
    ):
        assert needle in text
    assert len(e.value.problems) == 7


def test_bad_variants_are_listed_with_the_other_problems(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(
        "preset: configs/smoke.yaml\nmethods: [gem]\nseeds: [0]\nprotocols: [cyclic]\n"
        "orders: {a: {scenes: [kitchen, living]}}\n"
        "variants: {r: {methods: [er], flags: {buffer.selection: reservoir}, seed: 1}, s: {flags: {seed: 2}},"
        " t: {methods: [er], seeds: [1, 1]}}\n"
    )
    with pytest.raises(SweepError) as e:
        load_sweep(f)
    text = str(e.value)
    assert "variants.r = " in text and "keys ['methods', 'flags', 'seeds']" in text
    assert "variants.s = " in text                      # no methods
    assert "variants.t.seeds = [1, 1]: a seed is listed twice" in text
    assert len(e.value.problems) == 3
    f.write_text(f.read_text().split("variants:")[0] + "variants: {r: {methods: [er], flags: {buffer.selection: fifo}}}\n")
    with pytest.raises(SweepError, match=r"variant=r: buffer.selection = 'fifo'.*expected one of"):
        expand(load_sweep(f))


def test_invalid_run_fails_before_any_launch(tmp_path):
    f = tmp_path / "typo.yaml"
    f.write_text(
        SMOKE.read_text()
        .replace("methods: [gem, finetune]", "methods: [gem, gemm]")
        .replace("preset: configs/smoke.yaml", f"preset: {REPO / 'configs/smoke.yaml'}")
    )
    p = sweep(str(f), "--output", str(tmp_path / "runs"), "--leaderboard-out", str(tmp_path / "lb"))
    assert p.returncode == 2
    assert "method=gemm" in p.stderr and "'gemm'" in p.stderr
    assert not (tmp_path / "runs").exists()


def test_ray_missing_gives_the_install_hint(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` raise ImportError
    rc = compare.main([str(SMOKE), "--launcher", "ray", "--output", str(tmp_path / "runs")])
    assert rc == 2
    assert "pip install -e '.[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


# ----------------------------------------------------------------------------- real sweeps


@pytest.mark.slow
def test_ray_launcher_gives_the_local_leaderboard(local_sweep, ray_killed_sweep):
    """conftest's ``ray_killed_sweep``: the Ray launcher, 2 workers, one run SIGKILLed mid-way
    and resumed by a second Ray sweep (shared with test_safety.py, which checks the kill and
    the resume): its leaderboard and every run's matrices are the local launcher's."""
    local_runs, local_lb = local_sweep
    ray_runs, victim = ray_killed_sweep["runs"], ray_killed_sweep["victim"]
    assert "launcher ray, 2 worker(s)" in ray_killed_sweep["first"]
    assert "launcher ray, 2 worker(s)" in ray_killed_sweep["relaunch"]
    expected = rows(local_lb)
    # one row per method: the two task orders are one config, averaged (task_orders = 2)
    assert len(expected) == 2 and all(r["task_orders"] == "2" for r in expected.values())
    assert rows(ray_killed_sweep["lb"]) == expected
    assert sorted(p.name for p in ray_runs.iterdir()) == sorted(p.name for p in local_runs.iterdir())
    for run in local_runs.iterdir():  # and the runs themselves, matrix by matrix
        assert result(ray_runs / run.name)["policies"] == result(run)["policies"]
        # one launch per run; the killed one launched again to resume
        assert (ray_runs / run.name / "log.txt").read_text().count("--run-name " + run.name) == \
            (2 if run.name == victim else 1)


@pytest.mark.slow
def test_relaunch_skips_finished_resumes_restarts_and_reports_failures(local_sweep, smoke_specs, tmp_path):
    local_runs, local_lb = local_sweep
    runs = tmp_path / "runs"
    shutil.copytree(local_runs, runs)
    args = (str(SMOKE), "--workers", "2", "--output", str(runs), "--leaderboard-out", str(tmp_path / "lb"))

    # 1. everything finished: nothing is launched, no file is touched
    mtimes = {f: f.stat().st_mtime_ns for f in runs.rglob("*")}
    p = sweep(*args)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "4 finished (skipped), 0 new, 0 to resume, 0 to restart" in p.stdout
    assert {f: f.stat().st_mtime_ns for f in runs.rglob("*")} == mtimes

    a, b, c, d = (
        next(s for s in smoke_specs if (s.method, s.order) == k)
        for k in (("gem", "default"), ("gem", "reversed"), ("finetune", "default"), ("finetune", "reversed"))
    )
    # 2a. A: interrupted for real after its first checkpoint (SIGTERM: run.py saves and exits 128 + 15)
    shutil.rmtree(runs / a.name)
    job = plan(a, runs)
    assert job.action == "fresh"
    proc = subprocess.Popen(job.command, cwd=REPO, env=repo_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not (runs / a.name / "checkpoint.pt").exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 143
    progress = result(runs / a.name)["progress"]
    assert result(runs / a.name)["status"] == "running" and 0 < progress["steps_done"] < progress["steps_total"]
    # 2b. B: a results.json that says running and no checkpoint -> restarted
    set_status(runs / b.name, "running")
    (runs / b.name / "checkpoint.pt").unlink()
    # 2c. C: a corrupt checkpoint -> its resume fails (non-zero exit), the others go on
    set_status(runs / c.name, "running")
    (runs / c.name / "checkpoint.pt").write_bytes(b"not a checkpoint")
    assert [plan(s, runs).action for s in (a, b, c, d)] == ["resume", "restart", "resume", "skip"]

    p = sweep(*args)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "1 finished (skipped), 0 new, 2 to resume, 1 to restart" in p.stdout
    assert f"FAILED  {c.name}: exit status 2" in p.stdout
    assert "not a torch.save archive" in p.stdout  # the tail of C's log, printed with the failure
    assert f"remove {runs / c.name}" in p.stdout
    assert "--resume " + str(runs / a.name) in (runs / a.name / "log.txt").read_text()
    assert "--overwrite" in (runs / b.name / "log.txt").read_text()
    expected = rows(local_lb)
    got = rows(tmp_path / "lb")
    # the resumed A and the restarted B give the uninterrupted runs' numbers (gem's row, both
    # orders); C is not finished, so finetune's row holds D's order alone
    gem_hash = a.name.split("-")[3]
    # identical_to depends on the other rows: with finetune's one order gem has no twin left
    assert {k: v for k, v in got[gem_hash].items() if k != "identical_to"} == \
        {k: v for k, v in expected[gem_hash].items() if k != "identical_to"}
    assert expected[gem_hash]["identical_to"] == "finetune" and got[gem_hash]["identical_to"] == ""
    fine_hash = c.name.split("-")[3]
    assert got[fine_hash]["task_orders"] == "1" and expected[fine_hash]["task_orders"] == "2"

    # 3. the fix the message names (remove the bad checkpoint): C is restarted and finishes
    (runs / c.name / "checkpoint.pt").unlink()
    p = sweep(*args)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "3 finished (skipped), 0 new, 0 to resume, 1 to restart" in p.stdout
    assert rows(tmp_path / "lb") == expected


def test_a_diverged_run_is_skipped_not_resumed(smoke_specs, tmp_path):
    """A diverged run's folder (results.json status diverged, its last checkpoint kept) is a
    measured outcome: a re-launched sweep skips it instead of resuming it (a resume is refused)."""
    spec = smoke_specs[0]
    run_dir = tmp_path / spec.name
    run_dir.mkdir()
    (run_dir / "checkpoint.pt").write_bytes(b"kept")
    for status, action in (("running", "resume"), ("diverged", "skip"), ("finished", "skip")):
        (run_dir / "results.json").write_text(json.dumps({"status": status}))
        assert plan(spec, tmp_path).action == action, status
