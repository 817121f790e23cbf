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

from llftc_bench.cli.summary import _ordered, replace_block

BEGIN = "<!-- methods table: python -m llftc_bench.cli.catalog --write docs/methods.md -->"
END = "<!-- end of methods table -->"


def methods_table() -> list[str]:
    """The Markdown lines of the table (between the markers); links are relative to docs/."""
    from llftc_bench.methods import METHODS

    lines = ["| `--method` | reference | what it trains on | file |", "| --- | --- | --- | --- |"]
    for name in _ordered(set(METHODS)):
        cls = METHODS[name]
        if not cls.reference or not cls.trains_on:
            raise ValueError(f"method {name!r} ({cls.__module__}.{cls.__qualname__}) has no reference or trains_on: "
                             "give its class both (a row of docs/methods.md's methods table)")
        path = cls.__module__.replace(".", "/") + ".py"
        lines.append(f"| `{name}` | {cls.reference} | {cls.trains_on} | [`{Path(path).name}`](../{path}) |")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m llftc_bench.cli.catalog", description=__doc__.split("\n\n")[0])
    p.add_argument("--write", type=Path, default=None, metavar="MARKDOWN",
                   help="replace the methods table block in this file (docs/methods.md)")
    args = p.parse_args(argv)
    lines = methods_table()
    if args.write is None:
        print("\n".join(lines))
        return 0
    try:
        args.write.write_text(replace_block(args.write.read_text(), lines, BEGIN, END))
    except (OSError, ValueError) as e:
        print(f"llftc_bench.cli.catalog: error: {args.write}: {e}", file=sys.stderr)
        return 2
    print(f"wrote the methods table into {args.write}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
