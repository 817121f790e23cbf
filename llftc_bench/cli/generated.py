"""The tail every table generator shares (``cli.catalog``, ``cli.suite_tables``, ``cli.summary``):
print the table, or write it between its markers and say so; a file that cannot be read or
written, or lacks its markers, exits with status 2 in one line naming it."""
from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path


def print_or_write(prog: str, path: Path | None, lines: Callable[[], Sequence[str]],
                   write: Callable[[Path], str]) -> int:
    """Without ``path`` print ``lines()``; else ``write(path)``, which returns what it wrote (for
    the closing line). Returns the exit status."""
    try:
        if path is None:
            print("\n".join(lines()))
            return 0
        what = write(path)
    except (OSError, ValueError) as e:
        print(f"{prog}: error: {path}: {e}", file=sys.stderr)
        return 2
    print(f"wrote {what} into {path}")
    return 0


__all__ = ["print_or_write"]
