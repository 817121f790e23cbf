"""The rendering: the leaderboard's tables (:mod:`~llftc_bench.reports.leaderboard`, with its text in
:mod:`~llftc_bench.reports.leaderboard_text` and provenance in :mod:`~llftc_bench.reports.provenance`), the
README's summary (:mod:`~llftc_bench.reports.summary`), the generated tables of the docs
(:mod:`~llftc_bench.reports.catalog`, :mod:`~llftc_bench.reports.suite_tables`), the figures
(:mod:`~llftc_bench.reports.plot`, :mod:`~llftc_bench.reports.plot_boards`,
:mod:`~llftc_bench.reports.figure_style`), what a run prints and logs at its end
(:mod:`~llftc_bench.reports.report`) and the suites the leaderboards know (:mod:`~llftc_bench.reports.suites`).

The layer above outputs | config | analysis and below :mod:`llftc_bench.experiments`: it turns
result files (through :mod:`llftc_bench.protocol.results`) and analysis's rows into text and
figures, and parses no command line (the commands in :mod:`llftc_bench.cli` do, and call it). The
suites are here, not in experiments, since a leaderboard needs them without any sweep machinery.
"""
