"""Does a refactor change any number? Record the result files of a fixed set of runs, then
compare two recordings field by field.

    python benchmarks/same_results.py record OUT            # the default run (gem) + every method on the smoke preset
    python benchmarks/same_results.py record OUT --quick    # the smoke runs only (about 1 minute)
    python benchmarks/same_results.py compare BEFORE AFTER   # exit 0 when identical, 1 listing every difference

To check a change: ``record`` at the commit before it (``git worktree add /tmp/before REV``, then
run this script from there with ``cwd`` = that worktree), ``record`` at the commit after, and
``compare``. Left out of the comparison, because they cannot be the same twice or change by
design: wall times and memory (``wall_time``, ``wall_time_s``, ``peak_rss_mb``), the commit
(``git_commit``), the result-file schema version (``schema``) and the package versions
(``versions``, which name the package's own version too), where the recording was
written (``config.output``), and of ``platform`` (the CPU pins, :mod:`llftc_bench.pins`) the
CPU's model name (``cpu_model``) and the host's values the pins replaced (``host_env``): the
pins make machines of different models and hosts of different settings compute the same
bits. Keys of :data:`ADDED` present only in the later recording are listed as added (a new
result field, a new config field at the default that reproduces the old behaviour), not
counted as differences. Everything else -- every episode,
success, action count, loss, matrix and metric -- must be equal.

The runs are subprocesses of ``python -m llftc_bench.run`` with the interpreter running this
script, from the current directory's checkout (``PYTHONPATH`` = the current directory).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

#: result-file keys that may differ between two recordings (at any depth)
IGNORED = frozenset({"wall_time", "wall_time_s", "peak_rss_mb", "git_commit", "schema", "versions", "output",
                     "cpu_model", "host_env"})
#: keys a later version adds to the result file by design (a new field, or a config field whose default is
#: what runs did before): a key of these found only in AFTER is listed as added, not counted as a difference
ADDED = frozenset({"buffer_stats", "selection", "memory_batch", "er", "max_loss", "platform", "task_just_trained",
                   "task_final", "derpp", "gdumb", "lwf"})
#: the methods of the smoke recording: every CLI method name (fixed here, so that a registry
#: change cannot silently shrink the comparison)
METHODS = ("gem", "finetune", "ewc", "ewc_online", "agem", "er", "joint", "single", "pi_only", "random",
           "derpp", "gdumb", "lwf")


def runs(quick: bool) -> dict[str, list[str]]:
    """Run name -> the flags of ``python -m llftc_bench.run``."""
    out = {f"smoke-{m}": ["--method", m, "--config", "configs/smoke.yaml"] for m in METHODS}
    if not quick:
        out["default-gem"] = ["--method", "gem"]
    return out


def record(out: Path, quick: bool) -> int:
    out.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    for name, flags in runs(quick).items():
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "llftc_bench.run", *flags, "--output", str(out), "--run-name", name,
               "--wandb", "disabled", "--overwrite"]
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if proc.returncode != 0:
            print(f"{name}: exit status {proc.returncode}\n{proc.stderr[-3000:]}", file=sys.stderr)
            return 1
        print(f"{name}: {time.perf_counter() - t0:.1f} s", flush=True)
    return 0


def differences(a, b, path: str = "", added: list[str] | None = None) -> list[str]:
    """Every place where ``a`` and ``b`` differ, outside :data:`IGNORED` keys; the paths of
    :data:`ADDED` keys found only in ``b`` go to ``added`` instead."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            if k in IGNORED:
                continue
            if k not in a and k in ADDED and added is not None:
                added.append(f"{path}/{k}")
            elif k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'after' if k not in a else 'before'}")
            else:
                out += differences(a[k], b[k], f"{path}/{k}", added)
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items before, {len(b)} after"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in differences(x, y, f"{path}[{i}]", added)]
    return [] if a == b and type(a) is type(b) else [f"{path}: {a!r} before, {b!r} after"]


def compare(before: Path, after: Path) -> int:
    names = sorted(p.parent.name for p in before.glob("*/results.json"))
    if not names:
        print(f"{before}: no */results.json; record first", file=sys.stderr)
        return 1
    bad = 0
    for name in names:
        b = after / name / "results.json"
        if not b.exists():
            print(f"{name}: missing in {after}")
            bad += 1
            continue
        added: list[str] = []
        diffs = differences(json.loads((before / name / "results.json").read_text()), json.loads(b.read_text()),
                            added=added)
        print(f"{name}: {'identical' if not diffs else f'{len(diffs)} difference(s)'}"
              + (f" (added: {', '.join(added)})" if added else ""))
        for d in diffs[:20]:
            print(f"  {d}")
        bad += bool(diffs)
    print(f"{len(names) - bad} of {len(names)} result files identical (ignoring {sorted(IGNORED)})")
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record", help="run the fixed set of runs into OUT")
    r.add_argument("out", type=Path)
    r.add_argument("--quick", action="store_true", help="the smoke runs only")
    c = sub.add_parser("compare", help="compare two recordings")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    args = parser.parse_args(argv)
    return record(args.out, args.quick) if args.cmd == "record" else compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
