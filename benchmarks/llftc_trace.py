"""Why are the LLfTC (Eq. 4) test episodes the same for every learning method? Trace them, compare.

    python benchmarks/llftc_trace.py record gem.jsonl -- --suite paper_learns --method gem --output /tmp/t --run-name gem
    python benchmarks/llftc_trace.py record er.jsonl -- --suite paper_learns --method er --output /tmp/t --run-name er
    python benchmarks/llftc_trace.py compare gem.jsonl er.jsonl   # two methods, same seed and order
    python benchmarks/llftc_trace.py buffer /tmp/t/gem /tmp/t/er   # the verbs of each run's final buffer
    python benchmarks/llftc_trace.py same leaderboards/paper_learns/runs   # which methods' LLfTC rows are identical

``record`` runs ``python -m llftc_bench.run`` (the flags after ``--``) in this process with
:meth:`~llftc_bench.agents.lookahead.LLfTCActor.choose` wrapped: every decision of every LLfTC
test episode is one JSON line: the test (row, task, episode index), the step, the agent's
``agent_pos``, pi_theta's proposal and its two largest logits (unmasked), pi's proposal, each
simulated candidate (verb, object, executed, sub-goals completed, B; null for +inf, pi_theta's
first) and what was executed and by whom. The wrapper only reads: it calls the original
``choose`` and records what the proposals, the simulated steps and the cost function return,
and evaluates pi_theta's net once more without a gradient, so the run's result file is the one
an untraced run writes (tests/test_llftc_identity.py checks it on the smoke preset).

``compare`` aligns two traces decision by decision and counts, per test row, the decisions on
the same state (an episode is followed until the two trajectories split), the verbs A's
pi_theta proposes, who A executed (and how often every candidate failed, pi's retries too: the
tie at B = +inf goes to the first simulated, pi_theta's), the decisions whose two largest
logits are equal (to 5 decimals), those where the two pi_theta proposals differ, where that changed the executed
action, and otherwise why not (each trace's pi_theta candidate proposed pi's action, or lost to
pi's: pi's completed the sub-goal, pi's B was lower, or pi_theta's failed). ``--json`` prints the
counts as one object. pi acts in every training episode, so the pairs offered to the buffer do
not depend on the method, and two methods with the same buffer settings train on the same
entries (joint keeps every pair); ``buffer`` prints their verbs from a run folder's last
checkpoint. ``same`` reads committed result files only: per seed and task order, the learning
methods grouped by identical last-row LLfTC episodes, and how many of each method's last-row
pi_theta-alone episodes equal gem's.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from collections import Counter
from pathlib import Path


def _verb(p) -> list:
    return [int(p.verb), int(p.obj)]


def install(path: Path) -> None:
    """Wrap ``LLfTCActor.choose`` and ``reset`` to write the trace to ``path`` (one line per decision)."""
    import torch

    from llftc_bench.agents import lookahead
    from llftc_bench.llftc.features import features
    from llftc_bench.protocol import trainer

    out = path.open("w", buffering=1)
    state = {"episode": -1, "step": 0, "test": None}
    orig_reset, orig_choose, orig_cost = lookahead.LLfTCActor.reset, lookahead.LLfTCActor.choose, lookahead.cost
    orig_test = trainer.Trainer._test

    def test(self, step):
        state["test"] = [step.row.key, step.task, step.i]
        return orig_test(self, step)

    def reset(self, env):
        state["episode"] += 1
        state["step"] = 0
        return orig_reset(self, env)

    def choose(self, env, last_success):
        props: list[tuple[str, list]] = []
        cands: list[dict] = []
        greedy_propose, explore_propose, step_action = self.greedy.propose, self.explore.propose, env.step_action

        def g(e, ls):
            p = greedy_propose(e, ls)
            props.append(("pi_theta", _verb(p)))
            return p

        def x(e, ls):
            p = explore_propose(e, ls)
            props.append(("pi", _verb(p)))
            return p

        def step(verb, obj=-1):
            result, completed = step_action(verb, obj)
            cands.append({"verb": int(verb), "obj": int(obj), "ok": bool(result.success), "completed": int(completed)})
            return result, completed

        def cost(*a, **k):
            b = orig_cost(*a, **k)
            cands[-1]["B"] = None if math.isinf(b) else float(b)
            return b

        with torch.no_grad():
            logits = self.greedy.net(features(env.state, self.greedy.feature_set))
        pos = [round(float(v), 4) for v in env.state["agent_pos"]]
        self.greedy.propose, self.explore.propose, env.step_action = g, x, step
        lookahead.cost = cost
        try:
            best, by = orig_choose(self, env, last_success)
        finally:
            del self.greedy.propose, self.explore.propose, env.step_action
            lookahead.cost = orig_cost
        top = torch.topk(logits, 2)
        out.write(json.dumps({
            "episode": state["episode"], "test": state["test"], "step": state["step"], "pos": pos,
            "theta": next(v for k, v in props if k == "pi_theta"), "pi": next(v for k, v in props if k == "pi"),
            "logits_top2": [[int(i), round(float(v), 5)] for v, i in zip(top.values, top.indices, strict=True)],
            "cands": cands, "chosen": _verb(best.proposal), "by": by,
        }) + "\n")
        state["step"] += 1
        return best, by

    lookahead.LLfTCActor.reset, lookahead.LLfTCActor.choose = reset, choose
    trainer.Trainer._test = test


def load(path: Path) -> dict[tuple, dict]:
    """A trace by (row, task, test episode, step)."""
    return {(*d["test"], d["step"]): d for d in map(json.loads, path.read_text().splitlines())}


def why_theta_lost(d: dict) -> str:
    """Why pi_theta's candidate (the first simulated) was not executed at decision ``d``."""
    theta, pi = d["cands"][0], d["cands"][1]
    if theta["B"] is None:
        return "pi_theta's action failed (B = +inf)"
    if pi["completed"] and not theta["completed"]:
        return "pi's completes the sub-goal"
    return "pi's B is lower"


def compare(a: Path, b: Path) -> dict[str, dict[str, int]]:
    """Per test row: the decisions of A and B on the same state (until their episodes split), those
    where pi_theta's proposals differ, where that changed the executed action, and otherwise why not;
    pi_theta's verbs in A; the decisions whose two largest pi_theta logits are equal."""
    from llftc_bench.sim.actions.vocabulary import ACTION_NAMES

    ta, tb = load(a), load(b)
    rows: dict[str, Counter] = {}
    split: set[tuple] = set()
    for key in sorted(set(ta) | set(tb), key=lambda k: (str(k[0]), k[1], k[2], k[3])):
        c = rows.setdefault(key[0], Counter())
        episode = key[:3]
        if episode in split:
            continue  # after an episode's trajectories split the states differ: not comparable
        da, db = ta.get(key), tb.get(key)
        if da is None or db is None or da["pos"] != db["pos"] or da["pi"] != db["pi"]:
            split.add(episode)
            c["episodes split"] += 1
            continue
        c["decisions"] += 1
        c[f"A chose {da['by']}"] += 1
        if all(x["B"] is None for x in da["cands"]):  # every candidate failed: the first simulated is executed
            c[f"A chose {da['by']}, every candidate failed"] += 1
        c[f"A's pi_theta proposes {ACTION_NAMES[da['theta'][0]]}"] += 1
        c["pi_theta logits equal"] += da["logits_top2"] == db["logits_top2"]
        if da["theta"] == db["theta"]:
            continue
        c["pi_theta's proposals differ"] += 1
        if da["chosen"] != db["chosen"]:
            c["... and the executed action differs"] += 1
            split.add(episode)
            continue
        for name, d in (("A", da), ("B", db)):
            if d["theta"] == d["pi"]:
                c[f"... {name}'s pi_theta proposes pi's action"] += 1
            else:
                c[f"... {name}'s pi_theta candidate lost: {why_theta_lost(d)}"] += 1
    return {row: dict(c) for row, c in rows.items()}


def buffer_actions(run: Path) -> dict[str, int]:
    """The verbs of the shared buffer in ``run``'s last checkpoint (``checkpoint.pt``), with their counts."""
    import torch

    from llftc_bench.sim.actions.vocabulary import ACTION_NAMES

    entries = torch.load(run / "checkpoint.pt", weights_only=True)["buffer"]["entries"]
    verbs, counts = torch.unique(entries["action"], return_counts=True)
    return {ACTION_NAMES[int(v)]: int(c) for v, c in zip(verbs, counts, strict=True)}


def _last_row(res: dict, policy: str) -> tuple:
    eps = [e for e in res["episodes"] if e["policy"] == policy and e["phase"] == "test"]
    last = eps[-1]["after_task"] if eps else None
    return tuple((e["task"], e["seed"], e["success"], e["actions"], e["failed_actions"],
                  json.dumps(e["chosen_by"], sort_keys=True)) for e in eps if e["after_task"] == last)


def same_episodes(runs: Path) -> list[tuple[int, str, list[list[str]], dict[str, float]]]:
    """For each (seed, task order) of the result files under ``runs``: the learning methods grouped
    by identical last-row LLfTC episodes (task, seed, success, actions, failed actions, chosen_by),
    and each method's share of last-row pi_theta-alone episodes equal to gem's (when gem ran)."""
    by_run: dict[tuple[int, str], dict[str, dict]] = {}
    for f in sorted(runs.glob("*/results.json")):
        res = json.loads(f.read_text())
        if _last_row(res, "llftc"):
            by_run.setdefault((res["seed"], ",".join(res["task_order"])), {})[res["method"]] = res
    out = []
    for (seed, order), methods in sorted(by_run.items()):
        groups: dict[tuple, list[str]] = {}
        for m, res in sorted(methods.items()):
            groups.setdefault(_last_row(res, "llftc"), []).append(m)
        agree = {}
        if "gem" in methods:
            ref = _last_row(methods["gem"], "pi_theta")
            for m, res in sorted(methods.items()):
                mine = _last_row(res, "pi_theta")
                agree[m] = sum(x == y for x, y in zip(ref, mine, strict=True)) / len(ref)
        out.append((seed, order, list(groups.values()), agree))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record", help="run llftc_bench.run with the trace; the run's flags after --")
    r.add_argument("trace", type=Path)
    r.add_argument("flags", nargs=argparse.REMAINDER)
    c = sub.add_parser("compare", help="compare two traces of the same seed and order")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    c.add_argument("--json", action="store_true", help="print the counts as one JSON object")
    q = sub.add_parser("same", help="committed runs: methods with identical last-row LLfTC episodes, per seed and order")
    q.add_argument("runs", type=Path, help="a folder of run folders, e.g. leaderboards/paper_learns/runs")
    k = sub.add_parser("buffer", help="the verbs of the shared buffer in each run folder's last checkpoint")
    k.add_argument("runs", type=Path, nargs="+")
    args = ap.parse_args()
    if args.cmd == "same":
        for seed, order, groups, agree in same_episodes(args.runs):
            print(f"seed {seed}, order {order}: identical LLfTC last rows: {' | '.join(map(', '.join, groups))}")
            print("  pi_theta alone, last row, share of episodes equal to gem's: "
                  + ", ".join(f"{m} {v:.2f}" for m, v in agree.items()))
        return 0
    if args.cmd == "buffer":
        for run in args.runs:
            print(f"{run}: {buffer_actions(run)}")
        return 0
    if args.cmd == "compare":
        counts = compare(args.a, args.b)
        if args.json:
            print(json.dumps(counts))
            return 0
        print(f"A: {args.a}, B: {args.b}")
        for row, c in counts.items():
            print(f"row {row}:")
            for k, v in c.items():
                print(f"{v:8d}  {k}")
        return 0
    from llftc_bench.cli.run import main as run_main

    install(args.trace)
    flags = args.flags[1:] if args.flags[:1] == ["--"] else args.flags
    return run_main(flags)


if __name__ == "__main__":
    sys.exit(main())
