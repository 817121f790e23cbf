"""Bad input to every command line (run, compare, leaderboard, plot), as a user gives it.

Each case runs the real CLI in a subprocess and must end with a short message on stderr
(no traceback, at most :data:`MAX_LINES` lines), a non-zero exit status, the fragments the
case lists, and -- for the cases aimed at a finished run -- that run's folder byte for
byte as it was. The cases only validate (nothing trains), so they run side by side.
Files that would run code if loaded unsafely (YAML ``!!python/object/apply`` tags in a
preset, a scene file and a sweep file) are refused without running it: the file their
payload would create never appears. Bad checkpoints and the run-folder lock are in
``tests/test_safety.py``.
"""
from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import repo_env

REPO = Path(__file__).resolve().parents[1]
SMOKE = ["--config", "configs/smoke.yaml", "--wandb", "disabled"]
#: a refusal is short: the message and a hint, not a page
MAX_LINES = 12
#: refused commands run at once
PARALLEL = 6


def _popen(module: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", f"llftc_bench.{module}", *args], cwd=REPO, env=repo_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A folder of bad files and a finished smoke run (``{run}``) the refusals must not touch."""
    tmp = tmp_path_factory.mktemp("bad")
    (tmp / "broken.yaml").write_text("method: gem\nepochs: [1\n")
    (tmp / "unknown_key.yaml").write_text("method: gem\nepochz: 3\n")
    (tmp / "a_file").write_text("not a folder\n")
    (tmp / "not_json").mkdir()
    (tmp / "not_json" / "results.json").write_text("{\"config\": ")
    (tmp / "no_config").mkdir()
    (tmp / "no_config" / "results.json").write_text("[1, 2, 3]")
    (tmp / "sweep_broken.yaml").write_text("methods: [gem\n")
    (tmp / "sweep_method.yaml").write_text(
        f"preset: {REPO / 'configs/smoke.yaml'}\nmethods: [gemm]\nseeds: [0]\nprotocols: [cyclic]\n"
        "orders: {default: {scenes: [kitchen, living]}}\n")
    (tmp / "sweep_key.yaml").write_text(
        f"preset: {REPO / 'configs/smoke.yaml'}\nmethods: [gem]\nseeds: [0]\nprotocols: [cyclic]\n"
        "orders: {default: {scenes: [kitchen, living]}}\nworkerz: 3\n")
    (tmp / "sweep_preset.yaml").write_text(
        "preset: configs/nope.yaml\nmethods: [gem]\nseeds: [0]\nprotocols: [cyclic]\n"
        "orders: {default: {scenes: [kitchen, living]}}\n")
    (tmp / "bad.csv").write_text("this,is\nnot,a leaderboard\n")
    marker = tmp / "pwned"
    payload = f'!!python/object/apply:os.system ["touch {marker}"]'
    (tmp / "evil_preset.yaml").write_text(f"method: {payload}\n")
    (tmp / "evil_scene.yaml").write_text(f"name: {payload}\n")
    (tmp / "evil_sweep.yaml").write_text(f"preset: {payload}\nmethods: [gem]\n")
    (tmp / "folder_scene.yaml").mkdir()
    (tmp / "binary.json").write_bytes(b"\xff\xfe\x00\x01")
    (tmp / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (tmp / "lb_deep" / "x").mkdir(parents=True)
    (tmp / "lb_deep" / "x" / "results.json").write_text("[" * 100_000 + "]" * 100_000)
    (tmp / "lb_types" / "x").mkdir(parents=True)
    (tmp / "lb_types" / "x" / "results.json").write_text(json.dumps(
        {"method": "gem", "protocol": "cyclic", "config_hash": "abc", "seed": 0, "status": "finished",
         "metrics": {"acc": "high"}}))
    (tmp / "foreign_config").mkdir()
    (tmp / "foreign_config" / "results.json").write_text(json.dumps(
        {"method": "gem", "protocol": "cyclic", "config_hash": "abc", "seed": 0, "status": "running",
         "config": {"method": "gem", "epochz": 3}}))
    (tmp / "lb_runs" / "x").mkdir(parents=True)
    (tmp / "lb_runs" / "x" / "results.json").write_text("{\"status\": \"finished\", ")
    runs = tmp / "runs"
    proc = _popen("run", *SMOKE, "--output", str(runs), "--run-name", "done")
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return tmp, runs / "done"


#: (id, module, args, fragments of stderr); {tmp}: the work folder, {run}: the finished run
CASES = [
    # --- run: flags and values
    ("epochs 0", "run", [*SMOKE, "--epochs", "0"], ["epochs = 0", "expected a finite number >= 1"]),
    ("epochs not a number", "run", [*SMOKE, "--epochs", "three"], ["epochs = 'three'", "expected an integer"]),
    ("negative seed", "run", [*SMOKE, "--seed", "-1"], ["seed = -1"]),
    ("zero learning rate", "run", [*SMOKE, "--policy.lr", "0"], ["policy.lr = 0.0", "positive finite learning rate"]),
    ("zero-width layer", "run", [*SMOKE, "--policy.hidden", "100,0"], ["policy.hidden = [100, 0]"]),
    ("no actions", "run", [*SMOKE, "--env.max-actions", "0"], ["env.max_actions = 0"]),
    ("no test episodes", "run", [*SMOKE, "--eval.test-episodes", "0"], ["eval.test_episodes = 0"]),
    ("unknown protocol", "run", [*SMOKE, "--protocol", "spiral"], ["protocol = 'spiral'", "'cyclic'"]),
    ("unknown wandb mode", "run", [*SMOKE, "--wandb", "maybe"], ["wandb = 'maybe'", "'offline'"]),
    ("unknown navigation", "run", [*SMOKE, "--env.navigation", "fly"], ["env.navigation = 'fly'", "'teleport'"]),
    ("gamma above 1", "run", [*SMOKE, "--ewc.gamma", "2"], ["ewc.gamma = 2.0"]),
    ("negative derpp weights", "run", [*SMOKE, "--method", "derpp", "--derpp.alpha", "-1", "--derpp.beta", "nan"],
     ["derpp.alpha = -1.0 (from flag --derpp.alpha): expected a finite number >= 0, i.e. in [0, inf)",
      "derpp.beta = nan (from flag --derpp.beta): expected a finite number >= 0, i.e. in [0, inf)"]),
    ("tasks do not match scenes", "run", [*SMOKE, "--scenes", "kitchen,living,studio"],
     ["expected one goal task per scene"]),
    ("unknown flag", "run", [*SMOKE, "--epochz", "3"], ["unrecognized arguments: --epochz"]),
    # --- run: presets
    ("missing preset", "run", ["--config", "{tmp}/nope.yaml"], ["{tmp}/nope.yaml", "no such file"]),
    ("broken preset", "run", ["--config", "{tmp}/broken.yaml"], ["{tmp}/broken.yaml", "not valid YAML"]),
    ("unknown preset key", "run", ["--config", "{tmp}/unknown_key.yaml"], ["epochz: unknown key", "did you mean"]),
    # --- run: output paths and run folders
    ("output is a file", "run", [*SMOKE, "--output", "{tmp}/a_file"], ["{tmp}/a_file", "not a folder"]),
    ("run name with a slash", "run", [*SMOKE, "--run-name", "a/b"], ["run_name = 'a/b'"]),
    ("resume a missing folder", "run", ["--resume", "{tmp}/nowhere"], ["resume = '{tmp}/nowhere'"]),
    ("resume a folder of broken JSON", "run", ["--resume", "{tmp}/not_json"], ["not valid JSON"]),
    ("resume a result file without config", "run", ["--resume", "{tmp}/no_config"], ["no 'config' mapping"]),
    ("resume and overwrite", "run", ["--resume", "{run}", "--overwrite"], ["cannot be true together with resume"]),
    ("resume with another config", "run", ["--resume", "{run}", "--epochs", "3"],
     ["A resume folder from another config cannot continue"]),
    ("fresh run over a finished one", "run", [*SMOKE, "--output", "{run}/..", "--run-name", "done"],
     ["already holds a finished run; pass --overwrite"]),
    ("preset runs code if unsafely loaded", "run", ["--config", "{tmp}/evil_preset.yaml"],
     ["{tmp}/evil_preset.yaml", "not valid YAML"]),
    ("scene file runs code if unsafely loaded", "run", [*SMOKE, "--scenes", "{tmp}/evil_scene.yaml,living"],
     ["{tmp}/evil_scene.yaml", "not valid YAML"]),
    ("scene file is a folder", "run", [*SMOKE, "--scenes", "{tmp}/folder_scene.yaml,living"],
     ["{tmp}/folder_scene.yaml", "cannot be read as a scene file"]),
    ("task file is binary", "run", [*SMOKE, "--tasks", "{tmp}/binary.json,pickup_apple"],
     ["{tmp}/binary.json", "cannot be read as a goal-task file"]),
    ("task file nests too deep", "run", [*SMOKE, "--tasks", "{tmp}/deep.json,pickup_apple"],
     ["{tmp}/deep.json", "cannot be read as a goal-task file"]),
    ("output under a file", "run", [*SMOKE, "--output", "{tmp}/a_file/runs"], ["{tmp}/a_file is a file, not a folder"]),
    ("output cannot be made", "run", [*SMOKE, "--output", "/proc/llftc_bench_runs"],
     ["cannot use the run folder", "/proc/llftc_bench_runs"]),
    ("resume a result file of a foreign config", "run", ["--resume", "{tmp}/foreign_config"],
     ["cannot resume {tmp}/foreign_config", "epochz"]),
    # --- compare
    ("sweep file missing", "compare", ["{tmp}/nope.yaml"], ["{tmp}/nope.yaml"]),
    ("sweep not YAML", "compare", ["{tmp}/sweep_broken.yaml"], ["{tmp}/sweep_broken.yaml"]),
    ("sweep unknown method", "compare", ["{tmp}/sweep_method.yaml", "--output", "{tmp}/sw"], ["'gemm'"]),
    ("sweep unknown key", "compare", ["{tmp}/sweep_key.yaml", "--output", "{tmp}/sw"], ["workerz"]),
    ("sweep preset missing", "compare", ["{tmp}/sweep_preset.yaml", "--output", "{tmp}/sw"], ["configs/nope.yaml"]),
    ("zero workers", "compare", ["baselines/smoke.yaml", "--workers", "0", "--output", "{tmp}/sw"],
     ["--workers 0"]),
    ("sweep runs code if unsafely loaded", "compare", ["{tmp}/evil_sweep.yaml"],
     ["{tmp}/evil_sweep.yaml", "not valid YAML"]),
    ("sweep leaderboard out is a file", "compare",
     ["baselines/smoke.yaml", "--output", "{tmp}/sw", "--leaderboard-out", "{tmp}/a_file"], ["{tmp}/a_file"]),
    ("sweep output is a file", "compare", ["baselines/smoke.yaml", "--output", "{tmp}/a_file"], ["{tmp}/a_file"]),
    # --- leaderboard
    ("leaderboard runs folder missing", "leaderboard", ["--runs", "{tmp}/nowhere", "--out", "{tmp}/lb"],
     ["{tmp}/nowhere"]),
    ("leaderboard corrupt result file", "leaderboard", ["--runs", "{tmp}/lb_runs", "--out", "{tmp}/lb"],
     ["{tmp}/lb_runs/x/results.json"]),
    ("leaderboard result file nests too deep", "leaderboard", ["--runs", "{tmp}/lb_deep", "--out", "{tmp}/lb"],
     ["{tmp}/lb_deep/x/results.json", "nests too deep"]),
    ("leaderboard metric not a number", "leaderboard", ["--runs", "{tmp}/lb_types", "--out", "{tmp}/lb"],
     ["{tmp}/lb_types/x/results.json", "not a number"]),
    ("leaderboard out is a file", "leaderboard", ["--runs", "{run}/..", "--out", "{tmp}/a_file"], ["{tmp}/a_file"]),
    # --- plot
    ("plot a missing run", "plot", ["{tmp}/nowhere"], ["{tmp}/nowhere"]),
    ("plot a corrupt result file", "plot", ["{tmp}/not_json"], ["{tmp}/not_json"]),
    ("plot a malformed leaderboard", "plot", ["{run}", "--leaderboard", "{tmp}/bad.csv", "--out", "{tmp}/pl"],
     ["{tmp}/bad.csv"]),
    ("plot out is a file", "plot", ["{run}", "--out", "{tmp}/a_file"], ["{tmp}/a_file"]),
    ("plot a result file nested too deep", "plot", ["{tmp}/lb_deep/x", "--out", "{tmp}/pl"], ["nests too deep"]),
]


@pytest.fixture(scope="module")
def outcomes(work):
    tmp, run = work
    before = _digest(run)
    out, running, queue = {}, {}, list(CASES)
    while queue or running:  # at most PARALLEL at once: each imports torch and SAPIEN
        while queue and len(running) < PARALLEL:
            case, module, args, _ = queue.pop(0)
            running[case] = _popen(module, *[a.format(tmp=tmp, run=run) for a in args])
        case, proc = next(iter(running.items()))
        _, err = proc.communicate(timeout=300)
        out[case] = proc.returncode, err
        del running[case]
    return out, before, _digest(run)


@pytest.mark.slow
def test_no_payload_of_a_crafted_file_ran(work, outcomes):
    assert not (work[0] / "pwned").exists()


def test_there_are_thirty_or_more_distinct_cases():
    assert len({c[0] for c in CASES}) == len(CASES) >= 30
    assert {c[1] for c in CASES} == {"run", "compare", "leaderboard", "plot"}


@pytest.mark.parametrize("case, module, args, fragments", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_refused_with_a_short_message(work, outcomes, case, module, args, fragments):
    tmp, run = work
    rc, err = outcomes[0][case]
    assert rc != 0, (case, err)
    assert "Traceback" not in err, err
    assert len(err.strip().splitlines()) <= MAX_LINES, err
    for f in fragments:
        assert f.format(tmp=tmp, run=run) in err, (case, err)


def test_a_finished_run_is_never_changed_by_a_refused_command(outcomes):
    _, before, after = outcomes
    assert before == after
