"""The sweep machinery: sweep files and their expansion into runs (:mod:`~llftc_bench.experiments.sweep`),
each run's folder name (:mod:`~llftc_bench.experiments.runs`), what to do with each run and driving them
(:mod:`~llftc_bench.experiments.drive`) on a launcher (:mod:`~llftc_bench.experiments.launchers`: local
subprocesses or Ray tasks), and the tuning grid (:mod:`~llftc_bench.experiments.tuning`).

The layer above :mod:`llftc_bench.reports` and below :mod:`llftc_bench.cli`: it imports the config
(to validate every run before any is launched), protocol's result files (to tell a finished run) and
reports' suites (a sweep's ``suite:``); it parses no command line and prints no table of results (the
commands ``python -m llftc_bench.compare`` and ``.tune`` in :mod:`llftc_bench.cli` do, and call it).
"""
