"""The largest training loss of the committed runs, per suite, against the divergence bound.

    python benchmarks/run_losses.py [--bound 1e6]

Reads every ``leaderboards/**/runs/*/results.json`` and prints, per suite (its folder under
``leaderboards/``; ``runs`` is the default reference), how many runs there are by status and
the largest ``loss`` of a training episode among the finished runs under the bound, then every
run whose largest loss is above the bound, with the first training episode that crossed it
(task, episode number, loss): what ``policy.max_loss`` would have stopped as diverged.
"""
from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bound", type=float, default=1e6, help="the divergence bound (policy.max_loss)")
    args = parser.parse_args()
    largest: dict[str, tuple[float, str]] = {}
    statuses: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    over = []
    for path in sorted((REPO / "leaderboards").glob("**/runs/*/results.json")):
        suite = path.relative_to(REPO / "leaderboards").parts[0]
        d = json.loads(path.read_text())
        statuses[suite][d["status"]] += 1
        train = [e for e in d.get("episodes", []) if e.get("phase") == "train" and e.get("loss") is not None]
        top = max((e["loss"] for e in train), default=0.0)
        if top > args.bound:
            first = next(i for i, e in enumerate(train) if e["loss"] > args.bound)
            e = train[first]
            over.append(f"  {suite} {path.parent.name} ({d['status']}): largest {top:.3g}; first above the bound at "
                        f"training episode {first} (task {e['task']} = {e['scene']}): {e['loss']:.3g}")
        elif d["status"] == "finished" and top >= largest.get(suite, (0.0, ""))[0]:
            largest[suite] = (top, path.parent.name)
    print(f"largest training loss of a finished run under the bound {args.bound:g}, per suite:")
    for suite in sorted(statuses):
        top, run = largest.get(suite, (float("nan"), "-"))
        print(f"  {suite}: {top:.4g} ({run}); runs {dict(statuses[suite])}")
    print(f"runs above the bound: {len(over)}")
    print("\n".join(over))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
