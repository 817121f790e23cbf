"""``benchmarks/suite_cost.py`` on the smoke preset: its figures are those of the run it
made (every episode and action counted, PhysX time inside the episodes' time), and timing
the run changes none of its results (the result file equals a plain run's), also with the
``--breakdown`` timers, whose lines nest as they say."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

from conftest import stable

REPO = Path(__file__).resolve().parents[1]
SMOKE = ["--config", "configs/smoke.yaml", "--wandb", "disabled"]


def _run(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=300)


def figure(text: str, pattern: str) -> float:
    m = re.search(pattern, text, re.MULTILINE)
    assert m, f"no line matching {pattern!r} in:\n{text}"
    return float(m.group(1))


def test_suite_cost_figures_are_the_runs_and_change_no_result(tmp_path):
    p = _run("benchmarks/suite_cost.py", *SMOKE, "--breakdown", "--output", str(tmp_path / "timed"), "--run-name", "r")
    assert p.returncode == 0, p.stderr
    out = p.stdout
    plain = _run("-m", "llftc_bench.run", *SMOKE, "--output", str(tmp_path / "plain"), "--run-name", "r")
    assert plain.returncode == 0, plain.stderr

    res = json.loads((tmp_path / "timed" / "r" / "results.json").read_text())
    ref = json.loads((tmp_path / "plain" / "r" / "results.json").read_text())
    assert stable({**res, "config": {**res["config"], "output": ref["config"]["output"]}}) == stable(ref)

    wall = figure(out, r"^run wall time\s+([\d.]+) s")
    episodes = figure(out, r"^episodes\s+([\d.]+) s")
    physx = figure(out, r"^PhysX in episodes\s+([\d.]+) s")
    outside = figure(out, r"^outside episodes\s+([\d.]+) s")
    n_episodes = figure(out, r"\((\d+) episodes, \d+ actions\)")
    actions = figure(out, r"\(\d+ episodes, (\d+) actions\)")
    assert 0 < physx < episodes < wall, out
    assert abs(episodes + outside - wall) < 0.02, out
    assert n_episodes == len(res["episodes"]) and actions == sum(e["actions"] for e in res["episodes"]) > 0, out
    steps = figure(out, r"step [\d.]+ s in (\d+) calls")
    assert steps > 0, out
    ratio = figure(out, r"^episodes / PhysX\s+([\d.]+) x")
    assert abs(ratio - episodes / physx) <= 0.01 * ratio + 0.01, out
    ms = figure(out, r"^ms per action\s+([\d.]+)")
    assert abs(ms - 1e3 * episodes / actions) < 0.01 + 0.01 * ms, out
    assert 100 < figure(out, r"^peak memory\s+(\d+) MB") < 100_000, out

    def part(label: str) -> tuple[float, int]:
        m = re.search(rf"^  {re.escape(label)}\s+([\d.]+) s\s+[\d.]+ ms/action\s+[\d.]+ %\s+\((\d+) calls\)", out,
                      re.MULTILINE)
        assert m, f"no breakdown line {label!r} in:\n{out}"
        return float(m.group(1)), int(m.group(2))

    step_s, step_n = part("actions (LLfTCEnv.step_action)")
    verbs_s, verbs_n = part("  the executor's verbs (execute)")
    read_s, read_n = part("  perception (Perception.read)")
    choose_s, choose_n = part("Eq. 4 choice (LLfTCActor.choose)")
    assert step_n >= actions and verbs_n == step_n and read_n >= step_n, out  # candidates simulated too
    assert 0 < verbs_s < step_s < episodes and 0 < read_s < step_s, out
    llftc = sum(e["actions"] for e in res["episodes"] if e["policy"] == "llftc")
    assert choose_n == llftc > 0 and choose_s < episodes, out

