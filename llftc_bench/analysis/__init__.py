"""The leaderboards' analysis of result files: rows, per-episode statistics, gates, identical rows.

It reads what :mod:`llftc_bench.protocol` wrote (:class:`~llftc_bench.protocol.results.RunResults`)
and computes with :mod:`llftc_bench.evaluation`'s metrics and intervals; it reads no Config and
prints nothing. The commands of :mod:`llftc_bench.cli` (leaderboard, summary, plot) read the
files, pass each suite's declarations (its preset's ``leaderboard:`` section) in, and write
what this package returns.
"""
