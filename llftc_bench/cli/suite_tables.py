"""The suites tables of README.md and docs/suites.md, from the suites' presets: one row per suite.

    python -m llftc_bench.cli.suite_tables                          # print both (Markdown)
    python -m llftc_bench.cli.suite_tables --write README.md        # replace the blocks between their markers
    python -m llftc_bench.cli.suite_tables --write docs/suites.md

A suite is one file (``configs/suites/NAME.yaml``), so its rows are read from it: what it tests
is its ``description:`` (one line; not a setting of a run), its tasks are its ``scenes`` and
``tasks`` (each scene's file stem, then its tasks in order), its observation ``policy.features``,
its protocol ``protocol`` and ``epochs``, its memory ``buffer.capacity`` and ``buffer.per_task``.
The rows are in the leaderboard order (``leaderboard.position``). README.md holds the short table
(:data:`README_BEGIN`), docs/suites.md the long one (:data:`DOCS_BEGIN`); ``--write`` replaces
every block the file holds, so each table is the command's output (tests/test_docs.py checks that
it is) and a new suite's rows come with its preset.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.cli.generated import print_or_write
from llftc_bench.reports.suite_tables import docs_table, readme_table, write


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m llftc_bench.cli.suite_tables", description=__doc__.split("\n\n")[0])
    p.add_argument("--write", type=Path, default=None, metavar="MARKDOWN",
                   help="replace the suites table blocks in this file (README.md, docs/suites.md)")
    args = p.parse_args(argv)
    return print_or_write("llftc_bench.cli.suite_tables", args.write, lambda: readme_table() + [""] + docs_table(),
                          lambda path: f"{write(path)} suites table(s)")


if __name__ == "__main__":
    sys.exit(main())
