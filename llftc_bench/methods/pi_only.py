"""pi alone: no learning; the test acts with the initial policy pi only (the paper's RRT column, Table 2).

No reference beyond the paper's section 4.2. ``update`` is a no-op (``learns = False``) and
``test_policy = "pi"`` tells the trainer to test without pi_theta.
"""
from __future__ import annotations

from llftc_bench.methods.base import Method


class PiOnly(Method):
    """No learning; ``update`` returns zero steps and leaves the net untouched."""

    name = "pi_only"
    learns = False
    test_policy = "pi"
