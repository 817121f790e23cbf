"""The methods x suites table the README leads with, from the suites' leaderboards.

    python -m llftc_bench.cli.summary                 # print it (Markdown)
    python -m llftc_bench.cli.summary --write README.md   # replace the block between its markers

Reads ``leaderboards/<suite>/results.csv`` of every suite in :func:`~llftc_bench.reports.suites.leaderboard_suites`
that has one (written by ``python -m llftc_bench.compare baselines/<suite>.yaml``). A cell is
the method's pi_theta ACC with its 90% two-level interval (seeds, then test episodes), and
its BWT below it; a suite without a leaderboard yet is left out and named under the
table. When a suite's leaderboard has several rows of one method (other configs or
commits), the one with the most seeds is shown; where its rows hold several buffers (the
``budget`` suite), the row with the suite preset's buffer, and a second table gives the
methods x buffers (:func:`memory_table`). The README's block lies between
:data:`BEGIN` and :data:`END`; ``--write`` replaces it, so the README's table is always the
command's output (a test checks that it is).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.cli.generated import print_or_write
from llftc_bench.reports.summary import replace_block, table


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m llftc_bench.cli.summary", description=__doc__.split("\n\n")[0])
    p.add_argument("--leaderboards", type=Path, default=Path("leaderboards"),
                   help="the folder of the suites' leaderboards (default: leaderboards)")
    p.add_argument("--write", type=Path, default=None, metavar="README", help="replace the table block in this file")
    args = p.parse_args(argv)
    lines = table(args.leaderboards)

    def write(path: Path) -> str:
        path.write_text(replace_block(path.read_text(), lines))
        return "the suites table"

    return print_or_write("llftc_bench.cli.summary", args.write, lambda: lines, write)


if __name__ == "__main__":
    sys.exit(main())
