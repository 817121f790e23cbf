"""Fine-tuning: train on the current task's entries only; the lower reference for forgetting.

Follows the usual "naive"/"single" baseline of the continual-learning literature (e.g. GEM
paper section 5, "single"). Departure: its data is the current task's entries of the one
shared buffer (after the B-ranked shrink), not a fresh stream.
"""
from __future__ import annotations

from llftc_bench.methods.base import Method


class FineTune(Method):
    """No hook overridden: the base class's default ``train_entries`` is the current task's entries."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'the naive baseline (GEM paper, section 5, "single")'
    trains_on = "the current task's entries only: the lower reference for forgetting"

    name = "finetune"
