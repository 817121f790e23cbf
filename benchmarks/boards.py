"""The committed leaderboards' ``results.csv`` files: their intervals checked, and two versions compared.

    python benchmarks/boards.py check [ROOT]         # every mean/low/high triple whose mean is outside [low, high]
    python benchmarks/boards.py snapshot OUT [ROOT]  # copy every results.csv under ROOT to OUT (same relative paths)
    python benchmarks/boards.py diff OLD NEW [--min 0.01]  # every cell that moved by more than --min
    python benchmarks/boards.py time RUNS            # seconds to read a board's result files and aggregate them

``ROOT`` defaults to ``leaderboards``. ``check`` prints one line per triple outside its
interval and the count over every triple (exit 1 when any); ``diff`` pairs the rows of two
snapshots by (method, protocol, config_hash, memory) -- not the commit, which a regeneration
keeps -- and prints, per board and row, each numeric cell whose value changed by more than
``--min``, as Markdown lines for CHANGELOG.md. ``time`` reads ``RUNS`` (``collect``) and aggregates its rows
(``aggregate``: every bootstrap of the board) with the ``llftc_bench`` on ``PYTHONPATH``, and prints
the seconds of each; run it with another checkout on ``PYTHONPATH`` for a before/after.
"""
from __future__ import annotations

import argparse
import csv
import math
import shutil
import sys
from pathlib import Path

#: the columns that identify a row across two regenerations of one board
KEY = ("method", "protocol", "config_hash", "memory_capacity", "memory_per_task", "memory_selection")


def _read(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with path.open(newline="") as fh:
        r = csv.DictReader(fh)
        return list(r.fieldnames or []), list(r)


def _num(s: str) -> float:
    try:
        return float(s)
    except ValueError:
        return math.nan


def outside(header: list[str], row: dict[str, str]) -> list[tuple[str, float, float, float]]:
    """The triples ``<name>_mean``, ``_low``, ``_high`` of ``row`` whose mean lies outside [low, high]."""
    out = []
    for col in header:
        if not col.endswith("_mean"):
            continue
        name = col[: -len("_mean")]
        if f"{name}_low" not in header or f"{name}_high" not in header:
            continue
        m, lo, hi = (_num(row[f"{name}_{p}"]) for p in ("mean", "low", "high"))
        if all(math.isfinite(v) for v in (m, lo, hi)) and not lo - 1e-12 <= m <= hi + 1e-12:
            out.append((name, m, lo, hi))
    return out


def check(root: Path) -> int:
    files = sorted(root.rglob("results.csv"))
    total = bad = 0
    for f in files:
        header, rows = _read(f)
        triples = [c for c in header if c.endswith("_mean") and c[:-5] + "_low" in header]
        for row in rows:
            total += sum(1 for c in triples if math.isfinite(_num(row[c])))
            for name, m, lo, hi in outside(header, row):
                bad += 1
                print(f"{f}: {row['method']} {row['protocol']} {row['config_hash']}: {name} {m:.4f} "
                      f"[{lo:.4f}, {hi:.4f}]")
    print(f"{bad} of {total} mean/low/high triples in {len(files)} results.csv files have the mean outside "
          "[low, high]")
    return 1 if bad else 0


def snapshot(out: Path, root: Path) -> int:
    for f in sorted(root.rglob("results.csv")):
        dest = out / f.relative_to(root)
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(f, dest)
        print(dest)
    return 0


def _key(row: dict[str, str]) -> tuple[str, ...]:
    return tuple(row.get(k, "") for k in KEY)


def diff(old: Path, new: Path, minimum: float) -> int:
    for f in sorted(old.rglob("results.csv")):
        rel = f.relative_to(old)
        g = new / rel
        board = str(rel.parent) if str(rel.parent) != "." else "default"
        if not g.is_file():
            print(f"- {board}: results.csv gone")
            continue
        oh, orows = _read(f)
        nh, nrows = _read(g)
        by = {_key(r): r for r in nrows}
        lines = []
        for r in orows:
            n = by.get(_key(r))
            label = f"{r['method']}" + (f" {r['memory_capacity']} {r['memory_selection']}"
                                        if board == "budget" else "")
            if n is None:
                lines.append(f"  - {label}: row gone")
                continue
            cells = []
            for c in oh:
                if c not in nh or c in KEY:
                    continue
                a, b = _num(r[c]), _num(n[c])
                if math.isfinite(a) and math.isfinite(b) and abs(a - b) > minimum:
                    cells.append(f"`{c}` {a:.2f} -> {b:.2f}")
                elif math.isfinite(a) != math.isfinite(b):
                    cells.append(f"`{c}` {r[c] or 'empty'} -> {n[c] or 'empty'}")
            if cells:
                lines.append(f"  - {label}: " + "; ".join(cells))
        added = [c for c in nh if c not in oh]
        if added:
            lines.append(f"  - new columns: {', '.join(f'`{c}`' for c in added)}")
        print(f"- {board}:" + ("" if lines else " no cell moved by more than " + str(minimum)))
        print("\n".join(lines)) if lines else None
    return 0


def timing(runs: Path) -> int:
    import time

    from llftc_bench.analysis.leaderboard_rows import aggregate, collect

    t0 = time.perf_counter()
    results = collect([runs])
    t1 = time.perf_counter()
    rows = aggregate(results)
    t2 = time.perf_counter()
    print(f"{runs}: read {t1 - t0:.1f} s, aggregate (the bootstraps) {t2 - t1:.1f} s, {len(rows)} rows")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python benchmarks/boards.py", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("check")
    c.add_argument("root", nargs="?", type=Path, default=Path("leaderboards"))
    s = sub.add_parser("snapshot")
    s.add_argument("out", type=Path)
    s.add_argument("root", nargs="?", type=Path, default=Path("leaderboards"))
    d = sub.add_parser("diff")
    d.add_argument("old", type=Path)
    d.add_argument("new", type=Path)
    d.add_argument("--min", type=float, default=0.01)
    t = sub.add_parser("time")
    t.add_argument("runs", type=Path)
    a = p.parse_args(argv)
    if a.cmd == "check":
        return check(a.root)
    if a.cmd == "snapshot":
        return snapshot(a.out, a.root)
    if a.cmd == "time":
        return timing(a.runs)
    return diff(a.old, a.new, a.min)


if __name__ == "__main__":
    sys.exit(main())
