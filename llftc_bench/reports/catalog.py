"""The methods table of docs/methods.md, from the registry: one row per learning rule; the command that
writes it is :mod:`llftc_bench.cli.catalog`.
"""
from __future__ import annotations

from pathlib import Path

from llftc_bench.reports.summary import _ordered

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
