"""Registries whose names are known without importing what they name.

A command line checks its names (``--method``, ``--env.grasp``, ...) before anything is built,
and most of the registered classes sit in modules that import torch, TorchRL or SAPIEN
(seconds each). A :class:`LazyRegistry` holds each name with the ``"module:attribute"`` path
of what it names and imports the module the first time the name is looked up, so listing,
membership and validation cost nothing, and ``registry[name]`` gives the class as before.
A name can also be bound to an object directly (``METHODS["last_two"] = LastTwo``).

It sits in the bottom layer, beside :mod:`.resources` and :mod:`.pins`, because every layer
that names pluggable parts (sim's backends, llftc's policies and selections, methods) uses it
and it imports nothing of ``llftc_bench``.
"""
from __future__ import annotations

import importlib
from collections.abc import Iterator, MutableMapping
from typing import Any


class LazyRegistry(MutableMapping[str, Any]):
    """name -> object, in insertion order; each path ``"package.module:Attribute"`` is
    imported on the first lookup of its name. An object with a ``name`` attribute must
    carry its own key (a class registered under another name is a mistake, reported)."""

    def __init__(self, paths: dict[str, str]):
        self._entries: dict[str, Any] = {}
        self._paths: dict[str, str] = {}
        for name, path in paths.items():
            module, sep, attr = path.partition(":")
            if not (sep and module and attr):
                raise ValueError(f"registry entry {name!r}: path {path!r} is not 'package.module:Attribute'")
            self._paths[name] = path
            self._entries[name] = None

    def __getitem__(self, name: str) -> Any:
        if name not in self._entries:
            raise KeyError(name)
        if name in self._paths:
            module, _, attr = self._paths[name].partition(":")
            obj = getattr(importlib.import_module(module), attr)
            own = getattr(obj, "name", name)
            if isinstance(own, str) and own != name:
                raise LookupError(f"registry entry {name!r} points to {self._paths[name]}, whose name is {own!r}")
            self._entries[name] = obj
            del self._paths[name]
        return self._entries[name]

    def __setitem__(self, name: str, obj: Any) -> None:
        self._paths.pop(name, None)
        self._entries[name] = obj

    def __delitem__(self, name: str) -> None:
        self._paths.pop(name, None)
        del self._entries[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def path_of(self, name: str) -> str | None:
        """The ``"module:attribute"`` path of ``name`` while it is not yet imported, else None."""
        return self._paths.get(name)

    def __repr__(self) -> str:
        return f"LazyRegistry({list(self._entries)})"


__all__ = ["LazyRegistry"]
