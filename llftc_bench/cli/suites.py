"""The suites' leaderboard declarations: which suites there are, in which order, and their gates.

A suite is a preset ``configs/suites/NAME.yaml``; its ``leaderboard:`` section declares its
place in the README's methods x suites table (``position``), whether the paper's claims are
measured on its rows (``claims``) and its learnability gates with their kinds and thresholds
(``gates``; :func:`llftc_bench.analysis.gates.declared` reads them). Adding a suite is adding
its preset and its sweep file.
"""
from __future__ import annotations

from functools import cache

from llftc_bench.analysis.gates import GateDeclarationError, SuiteGates, declared
from llftc_bench.config.presets import load_preset, suite_leaderboard, suite_preset, suites


def _position(name: str) -> tuple[float, str]:
    section = suite_leaderboard(name)
    pos = section.get("position") if isinstance(section, dict) else None
    if pos is not None and (isinstance(pos, bool) or not isinstance(pos, int)):
        raise GateDeclarationError(f"configs/suites/{name}.yaml, leaderboard.position = {pos!r}: expected an integer")
    return (float("inf") if pos is None else float(pos), name)


@cache
def leaderboard_suites() -> tuple[str, ...]:
    """The shipped suites in their leaderboard order (``leaderboard.position``, then name)."""
    return tuple(sorted(suites(), key=_position))


@cache
def suite_gates(name: str) -> SuiteGates:
    """Suite ``name``'s declared gates and claims, with the binding budget of its shared buffer."""
    cfg = load_preset(suite_preset(name))
    capacity = None if cfg.buffer.per_task else cfg.buffer.capacity
    return declared(name, suite_leaderboard(name), capacity)


__all__ = ["leaderboard_suites", "suite_gates"]
