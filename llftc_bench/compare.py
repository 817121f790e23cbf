"""``python -m llftc_bench.compare``: the command line of :mod:`llftc_bench.cli.compare`."""
import sys

from llftc_bench.cli.compare import main

if __name__ == "__main__":
    sys.exit(main())
