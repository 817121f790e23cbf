"""Config fields: how one value is declared, named, typed, parsed and reported.

:func:`setting` declares a field of a config dataclass (default, one-line help, external
name; defined in :mod:`llftc_bench.methods.hyperparameters`, below the config layer, since a
method's section uses it too); :class:`Leaf` is one scalar field of the config tree (``policy.lr``) with its
checks; :class:`ConfigError` lists every problem at once.
"""
from __future__ import annotations

import typing
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from llftc_bench.methods.hyperparameters import setting


class ConfigError(ValueError):
    """One or more invalid config values; ``problems`` holds one line per problem."""

    def __init__(self, problems: Sequence[str]):
        self.problems = list(problems)
        n = len(self.problems)
        super().__init__(f"{n} config problem{'s' if n != 1 else ''}:\n  - " + "\n  - ".join(self.problems))


@dataclass(frozen=True)
class Leaf:
    """One scalar field of the config tree: ``section`` ("" for top level) + ``attr``."""

    section: str
    attr: str
    key: str  # external name within its section
    type: Any
    help: str
    results: bool
    default: Any = None
    hash_default: bool = True

    @property
    def name(self) -> str:
        """The dotted external name: ``policy.lr``, ``ewc.lambda``, ``method``."""
        return f"{self.section}.{self.key}" if self.section else self.key

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")

    def get(self, config: Any) -> Any:
        return getattr(getattr(config, self.section) if self.section else config, self.attr)

    def coerce(self, value: Any) -> Any:
        """A YAML/JSON value as this field's type; ValueError says what was expected."""
        return coerce(value, self.type)

    def parse(self, text: str) -> Any:
        """A command-line string as this field's type; ValueError says what was expected."""
        return coerce(from_text(text, self.type), self.type)


def short(value: Any) -> str:
    """A value as messages show it: tuples as the lists a user writes, long values cut."""
    text = repr(list(value) if isinstance(value, tuple) else value)
    return text if len(text) <= 200 else text[:197] + "..."


def _type_name(tp: Any) -> str:
    if tp is type(None):
        return "none"
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        return "a list of " + {str: "strings", int: "integers", float: "numbers"}.get(args[0], str(args[0]))
    if args:  # X | None
        return " or ".join(_type_name(a) for a in args)
    return {str: "a string", int: "an integer", float: "a number", bool: "true or false"}.get(tp, str(tp))


def coerce(value: Any, tp: Any) -> Any:
    """Check ``value`` against ``tp`` (str, int, float, bool, tuple[X, ...], X | None)."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        if not isinstance(value, list | tuple):
            raise ValueError(f"expected {_type_name(tp)}, e.g. [{_example(args[0])}, {_example(args[0])}]")
        return tuple(coerce(v, args[0]) for v in value)
    if args:  # Optional
        if value is None:
            return None
        return coerce(value, next(a for a in args if a is not type(None)))
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif tp is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
    elif tp is str:
        if isinstance(value, str):
            return value
    raise ValueError(f"expected {_type_name(tp)}")


def _example(tp: Any) -> str:
    return {int: "100", str: "kitchen", float: "0.5"}.get(tp, "...")


def from_text(text: str, tp: Any) -> Any:
    """A flag's string as a Python value of ``tp``'s shape (then :func:`_coerce` checks it)."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        items = [t.strip() for t in text.split(",")]
        if any(not t for t in items):
            raise ValueError(f"expected comma-separated values without empty items, e.g. "
                             f"{_example(args[0])},{_example(args[0])}")
        return [from_text(t, args[0]) for t in items]
    if args:  # Optional
        if text.strip().lower() in ("none", "null"):
            return None
        return from_text(text, next(a for a in args if a is not type(None)))
    try:
        if tp is int:
            return int(text)
        if tp is float:
            return float(text)
    except ValueError:
        raise ValueError(f"expected {_type_name(tp)}") from None
    return text


__all__ = ["ConfigError", "Leaf", "coerce", "from_text", "setting", "short"]
