"""A ``results.csv`` row's mean/low/high triples checked against their intervals.

A percentile interval that excludes its own estimate means the statistic's bootstrap is not
centred on it (episodes drawn unpaired across rows, or a threshold statistic resampled over
its episodes: docs/protocol-and-metrics.md); the leaderboard does not publish such a triple
(:func:`check_triples`), and ``benchmarks/boards.py check`` counts them over the committed boards.
"""
from __future__ import annotations

from collections.abc import Sequence


def outside_triples(header: Sequence[str], cells: Sequence[str]) -> list[str]:
    """The ``<name>_mean``, ``_low``, ``_high`` triples of one ``results.csv`` row whose mean lies
    outside [low, high], as ``name mean [low, high]`` (empty cells, undefined, are skipped)."""
    row = dict(zip(header, cells, strict=True))
    out = []
    for col in header:
        name = col[: -len("_mean")]
        if not col.endswith("_mean") or f"{name}_low" not in row or f"{name}_high" not in row:
            continue
        if "" in (row[col], row[f"{name}_low"], row[f"{name}_high"]):
            continue
        m, lo, hi = float(row[col]), float(row[f"{name}_low"]), float(row[f"{name}_high"])
        if not lo - 1e-12 <= m <= hi + 1e-12:
            out.append(f"{name} {m!r} [{lo!r}, {hi!r}]")
    return out


def check_triples(header: Sequence[str], cells: Sequence[str]) -> None:
    """ValueError naming the row and column when a triple of ``cells`` has its mean outside its interval."""
    bad = outside_triples(header, cells)
    if bad:
        row = dict(zip(header, cells, strict=True))
        raise ValueError(
            f"results.csv row {row.get('method')}/{row.get('protocol')}/{row.get('config_hash')}: "
            f"{'; '.join(bad)}: the mean is outside its interval; expected low <= mean <= high. Fix: give that "
            "statistic a bootstrap that holds its estimate (paired episodes; runs only for a threshold statistic, "
            "llftc_bench/evaluation/statistics.py)")


__all__ = ["check_triples", "outside_triples"]
