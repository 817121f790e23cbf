"""``python -m llftc_bench.plot``: the command line of :mod:`llftc_bench.cli.plot`."""
import sys

from llftc_bench.cli.plot import main

if __name__ == "__main__":
    sys.exit(main())
