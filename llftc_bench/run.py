"""``python -m llftc_bench.run``: the command line of :mod:`llftc_bench.cli.run`."""
import sys

from llftc_bench.cli.run import main

if __name__ == "__main__":
    sys.exit(main())
