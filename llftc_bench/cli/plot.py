"""``python -m llftc_bench.plot``: the arguments and exit statuses; the figures are
:mod:`llftc_bench.reports.plot`'s (one run's) and :mod:`llftc_bench.reports.plot_boards`'s (the leaderboard's).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.config.validate import not_a_folder
from llftc_bench.reports.plot import (
    DEFAULT_LEADERBOARD,
    load_results,
    plot_actions_over_training,
    plot_curve,
    plot_success_matrix,
)
from llftc_bench.reports.plot_boards import plot_budget, plot_leaderboard, read_leaderboard


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m llftc_bench.plot", description="PNG figures of a run and the leaderboard."
    )
    p.add_argument("run", type=Path, help="run folder holding results.json, e.g. runs/gem-cyclic-s0-ab12cd34ef56")
    p.add_argument(
        "--leaderboard",
        type=Path,
        default=None,
        help=f"leaderboard CSV for leaderboard.png (default: {DEFAULT_LEADERBOARD}, skipped when absent)",
    )
    p.add_argument("--out", type=Path, default=None, help="output folder (default: <run>/plots)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; prints each written file; errors go to stderr with status 2."""
    args = _parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        res = load_results(args.run)
        out = args.out or (args.run if args.run.is_dir() else args.run.parent) / "plots"
        blocker = not_a_folder(out)
        if blocker is not None:
            raise NotADirectoryError(f"--out {out}: {blocker} is a file, not a folder; expected a folder for the "
                                     "PNGs (created when missing). Fix: pass another --out")
        lb = args.leaderboard or DEFAULT_LEADERBOARD
        if lb.is_file():
            read_leaderboard(lb)  # a malformed leaderboard is refused before anything is written
        elif args.leaderboard is not None:
            raise FileNotFoundError(
                f"--leaderboard {lb} does not exist; expected the CSV written by python -m llftc_bench.leaderboard. "
                f"Fix: generate it first, or leave --leaderboard out."
            )
        out.mkdir(parents=True, exist_ok=True)
        written = [
            plot_success_matrix(res, out / "success_matrix.png"),
            plot_actions_over_training(res, out / "actions_over_training.png"),
        ]
        c = plot_curve(res, out / "curve.png")
        if c is not None:
            written.append(c)
        if lb.is_file():
            written.append(plot_leaderboard(lb, out / "leaderboard.png"))
            b = plot_budget(lb, out / "budget.png")
            if b is not None:
                written.append(b)
        else:
            print(f"no leaderboard CSV at {lb}: leaderboard.png skipped")
    except (FileNotFoundError, NotADirectoryError, ValueError, UnicodeDecodeError) as err:
        print(f"llftc_bench.plot: error: {err}", file=sys.stderr)
        return 2
    except (TypeError, KeyError, IndexError, AttributeError) as err:  # a result file of odd values
        print(f"llftc_bench.plot: error: {args.run}: holds values of the wrong type ({type(err).__name__}: {err}); "
              "expected a result file of llftc_bench.run. Fix: re-run it", file=sys.stderr)
        return 2
    for w in written:
        print(f"wrote {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
