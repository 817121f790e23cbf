"""``python -m llftc_bench.leaderboard``: the command line of :mod:`llftc_bench.cli.leaderboard`."""
import sys

from llftc_bench.cli.leaderboard import main

if __name__ == "__main__":
    sys.exit(main())
