"""The suites' leaderboard declarations: which suites there are, in which order, and their gates.

A suite is a preset ``configs/suites/NAME.yaml``; its ``leaderboard:`` section declares its
place in the README's methods x suites table (``position``), whether the paper's claims are
measured on its rows (``claims``) and its learnability gates with their kinds and thresholds
(``gates``; :func:`llftc_bench.analysis.gates.declared` reads them). A suite is that one file:
``python -m llftc_bench.compare --suite FILE --methods ...`` runs its orders and makes its
leaderboard with its gates, wherever the file is (a shipped suite is named by ``NAME``, any
other by its path, ending in ``.yaml``); a sweep file under ``baselines/`` pins a shipped
suite's reference comparison.
"""
from __future__ import annotations

from functools import cache
from pathlib import Path

from llftc_bench.analysis.gates import GateDeclarationError, SuiteGates, declared
from llftc_bench.config.presets import is_suite_file, load_preset, suite_leaderboard, suite_preset, suites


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


def suite_label(suite: str) -> str:
    """The name a suite's runs and leaderboard go under (``leaderboards/<label>``): a shipped suite's
    name, or a suite file's stem."""
    return Path(suite).stem if is_suite_file(suite) else suite


def check_suite(suite: str) -> str:
    """``suite`` itself when it names a shipped suite or an existing suite file whose ``leaderboard:``
    section reads (its gates); :class:`~llftc_bench.config.fields.ConfigError` or
    :class:`GateDeclarationError` naming the value otherwise."""
    suite_preset(suite)
    suite_gates(suite)
    return suite


@cache
def suite_gates(name: str) -> SuiteGates:
    """Suite ``name``'s (a shipped suite's name or a suite file's path) declared gates and claims,
    with the binding budget of its shared buffer."""
    cfg = load_preset(suite_preset(name))
    capacity = None if cfg.buffer.per_task else cfg.buffer.capacity
    return declared(name, suite_leaderboard(name), capacity)


__all__ = ["check_suite", "leaderboard_suites", "suite_gates", "suite_label"]
