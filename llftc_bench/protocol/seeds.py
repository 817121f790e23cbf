"""Run seeds: which are test seeds and which are validation seeds, defined here once.

A run seed s seeds everything of a run (its training episodes are seeds s * 1_000_003 + n, its
test episodes s * 1_000_003 + offset + ..., see :mod:`~llftc_bench.protocol.trainer`), so two
run seeds never share an episode. Run seeds ``>= VALIDATION_SEEDS_START`` are VALIDATION
seeds: a hyperparameter (EWC's lambda, ...) is chosen on them (``python -m llftc_bench.tune``)
and nowhere else; seeds below are TEST seeds, the ones results are reported on (the reference
sweeps use 0-4). Choosing a value on the test seeds would choose it on the very numbers it
is then judged by.
"""
from __future__ import annotations

from collections.abc import Iterable

#: run seeds from here on are validation seeds; below, test seeds
VALIDATION_SEEDS_START = 1000


def is_validation_seed(seed: int) -> bool:
    """True for a validation run seed (``seed >= VALIDATION_SEEDS_START``)."""
    return seed >= VALIDATION_SEEDS_START


def seed_split_problems(seeds: Iterable[int]) -> list[str]:
    """One line per seed of ``seeds`` that is a test seed (empty when all are validation seeds),
    naming the seed, the rule and the fix."""
    return [f"seed {s} is a test seed: run seeds >= {VALIDATION_SEEDS_START} are validation seeds, seeds below "
            f"{VALIDATION_SEEDS_START} are test seeds (VALIDATION_SEEDS_START in llftc_bench/protocol/seeds.py; "
            f"the reference sweeps test on 0-4), and a hyperparameter is chosen on validation seeds only. "
            f"Fix: pass seeds from {VALIDATION_SEEDS_START} on, e.g. --seeds {VALIDATION_SEEDS_START},"
            f"{VALIDATION_SEEDS_START + 1}" for s in seeds if not is_validation_seed(s)]
