"""Why the LLfTC (Eq. 4) test episodes of `paper_learns` are the same for every learning method
(docs/suites.md, `paper_learns`): after training, pi_theta proposes MoveAhead at every decision
of the lookahead, for two methods whose nets differ at every one of those decisions, so Eq. 4
gets the same two candidates and executes the same actions. Shown on a short real run of the
suite (two of its scenes, one pass) traced by ``benchmarks/llftc_trace.py``, whose trace
changes no result (checked on the smoke preset)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from conftest import REPO, repo_env, stable

TRACE = str(REPO / "benchmarks" / "llftc_trace.py")
#: `paper_learns` on two of its scenes for one pass, 2 test episodes per cell: its last row is "2"
SHORT = ["--suite", "paper_learns", "--scenes",
         "configs/scenes/variants/kitchen_paper.yaml,configs/scenes/variants/dining_paper.yaml",
         "--tasks", "pickup_apple,pickup_apple", "--epochs", "1", "--eval.test-episodes", "2",
         "--no-eval.pass-rows", "--wandb", "disabled"]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=REPO, env=repo_env(), capture_output=True, text=True,
                          timeout=600)


def _record(tmp: Path, method: str, flags: list[str]) -> tuple[Path, dict]:
    tmp.mkdir(parents=True, exist_ok=True)
    trace = tmp / f"{method}.jsonl"
    p = _run(TRACE, "record", str(trace), "--", *flags, "--method", method, "--output", str(tmp),
             "--run-name", method)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    return trace, json.loads((tmp / method / "results.json").read_text())


def _llftc(res: dict, row: str) -> list[tuple]:
    return [(e["task"], e["seed"], e["success"], e["actions"], e["failed_actions"], e["chosen_by"])
            for e in res["episodes"] if e["policy"] == "llftc" and e["after_task"] == row]


def test_the_trace_changes_no_result(tmp_path):
    flags = ["--config", "configs/smoke.yaml", "--method", "gem", "--wandb", "disabled"]
    trace, traced = _record(tmp_path / "traced", "gem", flags)
    p = _run("-m", "llftc_bench.run", *flags, "--output", str(tmp_path / "plain"), "--run-name", "gem")
    assert p.returncode == 0, p.stderr[-3000:]
    plain = json.loads((tmp_path / "plain" / "gem" / "results.json").read_text())
    assert stable({**traced, "config": {**traced["config"], "output": plain["config"]["output"]}}) == stable(plain)
    decisions = [json.loads(line) for line in trace.read_text().splitlines()]
    # one line per executed LLfTC action, each with its simulated candidates (pi_theta's first)
    assert len(decisions) == sum(e["actions"] for e in traced["episodes"] if e["policy"] == "llftc") > 0
    assert all(d["cands"][0]["verb"] == d["theta"][0] and d["chosen"] in (d["theta"], d["pi"]) for d in decisions)


def test_paper_learns_pi_theta_proposes_moveahead_at_every_llftc_decision_for_two_methods(tmp_path):
    a, res_a = _record(tmp_path, "finetune", SHORT)
    b, res_b = _record(tmp_path, "er", SHORT)
    p = _run(TRACE, "compare", str(a), str(b), "--json")
    assert p.returncode == 0, p.stderr[-3000:]
    rows = json.loads(p.stdout)
    last = rows["2"]
    executed = sum(e[3] for e in _llftc(res_a, "2"))
    # the two methods' nets differ at every decision of the last row (row 0: the same initial net) ...
    assert last["decisions"] == executed > 0 and "episodes split" not in last
    assert last.get("pi_theta logits equal", 0) == 0
    assert rows["0"]["pi_theta logits equal"] == rows["0"]["decisions"] > 0
    # ... yet both propose MoveAhead at every one, and that candidate is executed at some
    assert last["A's pi_theta proposes MoveAhead"] == last["decisions"]
    assert "pi_theta's proposals differ" not in last
    assert last["A chose pi_theta"] > 0
    # so the last row's LLfTC episodes are the same, episode by episode
    assert _llftc(res_a, "2") == _llftc(res_b, "2") != []


def test_the_claims_section_says_why_its_rows_can_be_one_number():
    from llftc_bench.analysis.gates import LLFTC_IDENTITY, claim_lines

    lines = claim_lines([])
    assert lines.index(LLFTC_IDENTITY) < lines.index("| row | claim | paper | runs | measured | verdict |")
