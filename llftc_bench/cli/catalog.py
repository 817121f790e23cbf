"""The methods table of docs/methods.md, from the registry: one row per learning rule.

    python -m llftc_bench.cli.catalog                            # print it (Markdown)
    python -m llftc_bench.cli.catalog --write docs/methods.md    # replace the block between its markers

A row is a name of :data:`llftc_bench.methods.METHODS` with its class's ``reference`` and
``trains_on`` and the file that defines it, in the order of the README's methods x suites table
(:data:`llftc_bench.cli.summary.ORDER`, then any other by name). The block lies between
:data:`BEGIN` and :data:`END`; ``--write`` replaces it, so the table is always the command's
output (tests/test_docs.py checks that it is) and a shipped method's row comes with its
registry line. Imports every rule's module (torch).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from llftc_bench.cli.generated import print_or_write
from llftc_bench.reports.catalog import BEGIN, END, methods_table
from llftc_bench.reports.summary import replace_block


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m llftc_bench.cli.catalog", description=__doc__.split("\n\n")[0])
    p.add_argument("--write", type=Path, default=None, metavar="MARKDOWN",
                   help="replace the methods table block in this file (docs/methods.md)")
    args = p.parse_args(argv)
    lines = methods_table()

    def write(path: Path) -> str:
        path.write_text(replace_block(path.read_text(), lines, BEGIN, END))
        return "the methods table"

    return print_or_write("llftc_bench.cli.catalog", args.write, lambda: lines, write)


if __name__ == "__main__":
    sys.exit(main())
