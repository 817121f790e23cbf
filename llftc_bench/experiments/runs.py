"""What a sweep knows of one run without running it: its folder name (:func:`run_name`, the runner's
own default, so that a run made by hand with the same flags lands in the sweep's folder) and the exit
status of a diverged run (:data:`EXIT_NONFINITE`, which the driver counts as done). Both are here,
below :mod:`llftc_bench.cli`, because the sweep machinery reads them and may not import the command line.
"""

from __future__ import annotations

from llftc_bench.config import Config, config_hash, order_id

__all__ = ["EXIT_NONFINITE", "run_name"]

EXIT_NONFINITE = 3  # training diverged (a NaN/inf loss or gradient, or a loss above policy.max_loss)


def run_name(cfg: Config) -> str:
    """``<method>-<protocol>-s<seed>-<config hash>-o<task order id>`` unless ``--run-name``; a
    ``module:Class`` method is written ``module.Class`` (a colon in a folder name breaks paths on
    some systems and in ``PATH``-like lists)."""
    method = cfg.method.replace(":", ".")
    return cfg.run_name or f"{method}-{cfg.protocol}-s{cfg.seed}-{config_hash(cfg)}-o{order_id(cfg)}"
