"""The command lines: ``python -m llftc_bench.run``, ``.compare``, ``.leaderboard``, ``.plot``, ``.tune``.

Owns turning a validated config into the objects of a run (:mod:`~llftc_bench.cli.build`),
running one (:mod:`~llftc_bench.cli.run`) and what it prints and logs at the end
(:mod:`~llftc_bench.cli.report`), sweeps (:mod:`~llftc_bench.cli.compare`, with the sweep
file in :mod:`~llftc_bench.cli.sweep` and the launchers in :mod:`~llftc_bench.cli.launchers`),
the leaderboard (:mod:`~llftc_bench.cli.leaderboard`), figures (:mod:`~llftc_bench.cli.plot`) and
choosing a hyperparameter on validation seeds (:mod:`~llftc_bench.cli.tune`).
Result files are read only through :mod:`llftc_bench.protocol.results`. The top layer: may
import every package, and is the only one that reads a :class:`~llftc_bench.config.Config`.
"""
