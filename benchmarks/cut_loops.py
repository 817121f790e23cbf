"""Does ``eval.cut_loops`` keep every test result? Run one config with it off and on, compare.

    python benchmarks/cut_loops.py                           # the default run (configs/default.yaml, gem)
    python benchmarks/cut_loops.py --config configs/smoke.yaml --method finetune

A pi_theta test episode whose greedy state repeats is cut and counted as the budget
(``run_episode``'s ``cut_loops``). This script runs the config twice (subprocesses of
``python -m llftc_bench.run`` from the current checkout, wandb disabled) and checks, episode
by episode, that success and the action count are the same, and that every matrix and
metric of the two result files is equal. Cut episodes differ, by design, in
``failed_actions``, ``chosen_by``, ``reason`` and ``wall_time`` (only what was executed).
Later episodes in the same scene may differ in those fields too, and are listed apart: a
scene's PhysX state after a reset depends a little on how many actions ran before it
(solver caches), and the LLfTC lookahead breaks ties between equal-cost candidates by what
it simulates. It prints the number of cut episodes, both wall times and their ratio; exit 1
when a success, an action count, a matrix or a metric differs.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: episode fields a cut may change (it executes fewer actions)
CUT_MAY_CHANGE = ("failed_actions", "chosen_by", "reason", "wall_time")
#: result-file sections compared whole
SECTIONS = ("matrices", "metrics", "metrics_by_policy", "cycle_metrics", "curve", "libero", "combined")


def run(out: Path, flags: list[str], cut: bool) -> tuple[dict, float]:
    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    name = "cut" if cut else "uncut"
    cmd = [sys.executable, "-m", "llftc_bench.run", *flags, "--output", str(out), "--run-name", name,
           "--wandb", "disabled", "--overwrite", "--eval.cut-loops" if cut else "--no-eval.cut-loops"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{name}: exit status {proc.returncode}\n{proc.stderr[-3000:]}")
    return json.loads((out / name / "results.json").read_text()), wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default=None, help="a preset (default: the default run's)")
    ap.add_argument("--method", default="gem")
    args = ap.parse_args()
    flags = ["--method", args.method] + (["--config", args.config] if args.config else [])
    with tempfile.TemporaryDirectory() as tmp:
        uncut, t_uncut = run(Path(tmp), flags, cut=False)
        cut, t_cut = run(Path(tmp), flags, cut=True)
    diffs: list[str] = []
    history: list[str] = []
    if len(uncut["episodes"]) != len(cut["episodes"]):
        diffs.append(f"{len(uncut['episodes'])} episodes uncut, {len(cut['episodes'])} cut")
    n_cut = 0
    for i, (a, b) in enumerate(zip(uncut["episodes"], cut["episodes"], strict=False)):
        was_cut = b["reason"].startswith("cycle:")
        n_cut += was_cut
        for k in sorted(set(a) | set(b)):
            if a.get(k) != b.get(k) and not (was_cut and k in CUT_MAY_CHANGE) and k != "wall_time":
                (history if k in CUT_MAY_CHANGE else diffs).append(
                    f"episode {i} ({a['policy']}, task {a['task']}, seed {a['seed']}): {k} "
                    f"{a.get(k)!r} uncut, {b.get(k)!r} cut")
    for sec in SECTIONS:
        if uncut.get(sec) != cut.get(sec):
            diffs.append(f"{sec} differs")
    tests = sum(e["policy"] == "pi_theta" and e["phase"] == "test" for e in cut["episodes"])
    print(f"pi_theta test episodes: {tests}, cut: {n_cut}")
    print(f"wall time uncut {t_uncut:.1f} s, cut {t_cut:.1f} s, ratio cut/uncut {t_cut / t_uncut:.2f}")
    for d in history[:20]:
        print("history (not a result):", d)
    for d in diffs[:50]:
        print("DIFFERENT:", d)
    print("identical success, actions, matrices and metrics" if not diffs else f"{len(diffs)} differences")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
