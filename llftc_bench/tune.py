"""``python -m llftc_bench.tune``: the command line of :mod:`llftc_bench.cli.tune`."""
import sys

from llftc_bench.cli.tune import main

if __name__ == "__main__":
    sys.exit(main())
