"""The share of each committed run's wall time spent outside its episodes, read from its result file.

    python benchmarks/committed_runs.py [RUNS FOLDER ...]   (default: every leaderboards/*/runs)

For every finished ``results.json`` in each folder: its own wall time (``wall_time_s``) and
the sum of its episodes' (``episodes[*].wall_time``: train and test episodes, reset to last
action); outside = 1 - episodes / wall, the scene builds, learning updates, checkpoints and
bookkeeping. Prints, per folder and for the sweep commit(s) its runs name, the number of
runs, the median and the largest share (with that run's name) and how many runs are above
the goal (``GOAL``, 10 %). ``benchmarks/suite_cost.py`` splits one run's outside time by
cause; this reads what the committed sweeps measured.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: the performance goal for the share of a run's wall time outside its episodes
GOAL = 0.10


def outside_shares(folder: Path) -> list[tuple[float, str, str]]:
    """(share outside episodes, run folder name, git commit) of each finished run in ``folder``."""
    out = []
    for f in sorted(folder.glob("*/results.json")):
        d = json.loads(f.read_text())
        if d.get("status") != "finished" or not d.get("wall_time_s"):
            continue
        episodes = sum(e["wall_time"] for e in d["episodes"])
        out.append((1.0 - episodes / d["wall_time_s"], f.parent.name, d.get("git_commit", "?")[:7]))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="*", type=Path, help="runs folders (default: leaderboards/*/runs)")
    args = ap.parse_args(argv)
    folders = args.folders or sorted((REPO / "leaderboards").glob("*/runs"))
    print(f"{'runs folder':34s} {'commit':>16s} {'runs':>5s} {'median':>7s} {'max':>7s} {'> goal':>7s}  largest")
    for folder in folders:
        shares = outside_shares(folder)
        if not shares:
            print(f"{str(folder):34s} no finished result files")
            continue
        worst = max(shares)
        commits = ",".join(sorted({c for _, _, c in shares}))
        over = sum(s > GOAL for s, _, _ in shares)
        label = str(folder.relative_to(REPO)) if folder.resolve().is_relative_to(REPO) else str(folder)
        print(f"{label:34s} {commits:>16s} {len(shares):5d} {statistics.median(s for s, _, _ in shares):7.1%} "
              f"{worst[0]:7.1%} {over:7d}  {worst[1]}")
    print(f"goal: at most {GOAL:.0%} of a run's wall time outside its episodes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
