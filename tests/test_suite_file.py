"""A suite is one file: ``python -m llftc_bench.compare --suite FILE`` for a suite preset outside the checkout.

Reference: the suite file written here is docs/suites.md's example, configs/smoke.yaml with
baselines/smoke.yaml's protocol and orders (checked), so its grid (2 methods x 1 seed x 2 orders x 1 protocol = 4 runs) must
have the very run names of baselines/smoke.yaml (same configs, same hashes), and the smoke
sweep's finished runs are its runs: compare skips all 4 and makes the leaderboard with the
gates the file declares. A shipped suite by name is its reference comparison's grid
(baselines/goals.yaml: 10 methods x 5 seeds x 2 orders = 100 runs, the same names).
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from llftc_bench.cli import compare
from llftc_bench.experiments.sweep import expand, load_sweep, suite_sweep

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "baselines" / "smoke.yaml"


def suite_file(folder: Path, name: str = "my_suite") -> Path:
    """The example suite file of docs/suites.md ("Adding a suite"), written to ``folder/NAME.yaml``."""
    doc = (REPO / "docs" / "suites.md").read_text()
    text = doc[doc.index("# my_suite.yaml"):]
    raw = yaml.safe_load(text[:text.index("```")])
    # the reference: configs/smoke.yaml under baselines/smoke.yaml's protocol and orders
    smoke = {**yaml.safe_load((REPO / "configs" / "smoke.yaml").read_text()), "protocol": "cyclic",
             "orders": yaml.safe_load(SMOKE.read_text())["orders"]}
    assert {k: v for k, v in raw.items() if k != "leaderboard"} == smoke
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def args(path: Path, *more: str) -> list[str]:
    return ["--suite", str(path), "--methods", "gem,finetune", "--seeds", "0", *more]


def test_a_suite_file_outside_the_checkout_expands_to_the_smoke_sweeps_runs(tmp_path, monkeypatch, capsys):
    path = suite_file(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert compare.main(args(path, "--dry-run")) == 0
    out = capsys.readouterr().out
    smoke = [r.name for r in expand(load_sweep(SMOKE))]
    assert len(smoke) == 4
    assert [line.split()[1] for line in out.splitlines() if line.startswith("fresh ")] == smoke
    # the default folders are the suite's, named by the file's stem, under the working directory
    assert f"4 runs in {tmp_path / 'leaderboards' / 'my_suite' / 'runs'}: 0 finished" in out
    assert f"--config {path} --method gem --protocol cyclic --seed 0 --scenes kitchen,living" in out


def test_a_shipped_suite_by_name_is_its_reference_comparison():
    ref = load_sweep(REPO / "baselines" / "goals.yaml")
    assert not ref.variants
    mine = suite_sweep("goals", ref.methods, ref.seeds)
    assert mine.suite == "goals" and mine.protocols == ("sequential",)  # the preset's protocol
    names = [r.name for r in expand(mine)]
    assert len(names) == 100 and names == [r.name for r in expand(ref)]


def test_a_suite_file_over_finished_runs_makes_its_leaderboard_with_its_gates(smoke_sweep, tmp_path, capsys):
    runs, _, _ = smoke_sweep
    copy, lb = tmp_path / "runs", tmp_path / "lb"
    shutil.copytree(runs, copy)
    path = suite_file(tmp_path)
    assert compare.main(args(path, "--output", str(copy), "--leaderboard-out", str(lb))) == 0
    assert f"4 runs in {copy}: 4 finished (skipped), 0 new" in capsys.readouterr().out
    readme = (lb / "README.md").read_text()
    assert readme.startswith("# llftc_bench leaderboard: suite `my_suite`")
    gates = readme[readme.index("## Learnability gates"):]
    assert "| GEM, ER beat finetune | gate |" in gates and "| joint on top |" not in gates
    assert f"--suite {path}" in readme


@pytest.mark.parametrize("argv, expected", [
    ([], "expected a sweep file or --suite NAME_OR_FILE, not neither"),
    ([str(SMOKE), "--suite", "goals"], "not both"),
    ([str(SMOKE), "--seeds", "0"], "--seeds goes with --suite"),
    (["--suite", "goals"], "--suite goals: expected --methods"),
    (["--suite", "goals", "--methods", "gem", "--seeds", "0,x"], "--seeds 0,x: 'x' is not an integer"),
    (["--suite", "nowhere.yaml", "--methods", "gem"], "--suite 'nowhere.yaml': no such file"),
    (["--suite", "gaols", "--methods", "gem"], "--suite 'gaols': no such suite"),
])
def test_bad_suite_arguments_name_the_value_and_the_fix(argv, expected, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert compare.main(argv) == 2
    assert expected in capsys.readouterr().err


def test_a_suite_file_named_as_a_shipped_suite_needs_its_own_folders(tmp_path, monkeypatch, capsys):
    path = suite_file(tmp_path, "goals")
    monkeypatch.chdir(tmp_path)
    assert compare.main(args(path, "--dry-run")) == 2
    assert "has the name of the shipped suite 'goals'" in capsys.readouterr().err
    assert compare.main(args(path, "--dry-run", "--output", "o", "--leaderboard-out", "lb")) == 0


def test_a_sweep_file_names_its_own_suite_file(tmp_path):
    path = suite_file(tmp_path)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"suite: {path.name}\npreset: {path.name}\nmethods: [gem]\nseeds: [0]\nprotocols: [cyclic]\n")
    loaded = load_sweep(sweep)
    assert loaded.suite == str(path) and [o.name for o in loaded.orders] == ["default", "reversed"]
