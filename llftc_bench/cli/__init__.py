"""The command lines: ``python -m llftc_bench.run``, ``.compare``, ``.leaderboard``, ``.plot``, ``.tune``,
and the generated tables' ``python -m llftc_bench.cli.summary``, ``.cli.catalog``, ``.cli.suite_tables``.

Each command module parses its arguments, checks them, calls the layers below and returns the exit
status. It owns turning a validated config into the objects of a run (:mod:`~llftc_bench.cli.build`)
and running one (:mod:`~llftc_bench.cli.run`); sweeps and tuning are :mod:`llftc_bench.experiments`,
tables, figures and what a run prints at its end :mod:`llftc_bench.reports`. The top layer: may
import every package, and is the only one that reads a :class:`~llftc_bench.config.Config`.
"""
