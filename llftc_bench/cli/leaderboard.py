"""``python -m llftc_bench.leaderboard``: the arguments, the checks of its paths and the exit statuses; the tables
it writes (``results.csv``, ``README.md``, ``all-columns.md``) are :mod:`llftc_bench.reports.leaderboard`'s.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.analysis.gates import GateDeclarationError
from llftc_bench.analysis.leaderboard_rows import (
    DEFAULT_RUNS,
    aggregate,
    collect_all,
)
from llftc_bench.config.fields import ConfigError
from llftc_bench.config.validate import not_a_folder
from llftc_bench.reports.leaderboard import DEFAULT_OUT, table_rows, write
from llftc_bench.reports.suites import check_suite, leaderboard_suites


def _suite(value: str) -> str:
    """``--suite``: a shipped suite's name or a suite file whose gates read (argparse's error otherwise)."""
    try:
        return check_suite(value)
    except (ConfigError, GateDeclarationError) as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m llftc_bench.leaderboard",
        description="Aggregate finished results.json files into leaderboards/results.csv, README.md and "
                    "all-columns.md.",
    )
    p.add_argument(
        "--runs",
        nargs="+",
        type=Path,
        default=None,
        help=f"folders searched for <run>/results.json (default: {DEFAULT_RUNS}, the committed result files)",
    )
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    p.add_argument("--suite", type=_suite, default=None, metavar="{" + ",".join(leaderboard_suites()) + "} | FILE",
                   help="the suite the runs measure, a name or a suite file's path (.yaml): adds the learnability "
                        "gates its preset declares to the README (llftc_bench/analysis/gates.py)")
    p.add_argument(
        "--wandb",
        choices=("disabled", "offline", "online"),
        default="disabled",
        help="also log the table as a wandb Table (default: disabled)",
    )
    p.add_argument(
        "--log-dir",
        type=Path,
        default=Path("runs"),
        help="where the wandb logger's run folder 'leaderboard' goes when --wandb is not disabled (default: runs)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status (errors go to stderr with status 2)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    runs = args.runs or [DEFAULT_RUNS]
    for flag, path in (("--out", args.out), ("--log-dir", args.log_dir)):
        blocker = not_a_folder(path)
        if blocker is not None and (flag == "--out" or args.wandb != "disabled"):
            print(f"llftc_bench.leaderboard: error: {flag} {path}: {blocker} is a file, not a folder; expected a "
                  "folder (created when missing). Fix: pass another path", file=sys.stderr)
            return 2
    try:
        every = collect_all(runs)
        results = [r for r in every if r.finished]
        rows = aggregate(results, every)
    except (TypeError, KeyError, IndexError, AttributeError) as err:  # a result file of odd values
        print(f"llftc_bench.leaderboard: error: a result file under {' '.join(map(str, runs))} holds values of "
              f"the wrong type ({type(err).__name__}: {err}); expected result files of llftc_bench.run. Fix: "
              "remove or re-run it", file=sys.stderr)
        return 2
    except (FileNotFoundError, ValueError) as err:
        print(f"llftc_bench.leaderboard: error: {err}", file=sys.stderr)
        return 2
    command = " ".join(["python -m llftc_bench.leaderboard", *map(shlex.quote, argv)]).strip()
    try:
        csv_path, readme = write(rows, args.out, command=command, suite=args.suite, results=results, every=every)
    except ValueError as err:  # a triple with its mean outside its interval (check_triples)
        print(f"llftc_bench.leaderboard: error: {err}", file=sys.stderr)
        return 2
    if args.wandb != "disabled":
        from llftc_bench.outputs.loggers import RunLogger

        header, cells = table_rows(rows)
        log = RunLogger(args.log_dir, "leaderboard", {"runs": [str(r) for r in runs]}, wandb_mode=args.wandb)
        log.log_table("leaderboard", header, cells)
        log.close()
    print(f"wrote {csv_path} and {readme}: {len(rows)} row(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
