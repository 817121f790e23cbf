"""Where the files shipped with llftc_bench are: the presets, scenes and goal tasks of ``configs/``.

The one place the code looks them up (``config.py``, ``sim/layout.py`` and ``sim/goals.py``
take their folders from :data:`CONFIG_DIR`). ``configs/`` is a top-level folder of the
repository; a built wheel carries the same files inside the package, as
``llftc_bench/configs`` (``setup.py`` maps the folder as package data). So:

- in a clone (an editable install, or the clone on ``PYTHONPATH``): the clone's own
  ``configs/``, found beside the package and ``pyproject.toml``; it comes first, so that a
  second clone or worktree on ``PYTHONPATH`` reads its own files, not those of the clone
  that was installed editable;
- else (installed from a wheel or an sdist): the package data, through
  :func:`importlib.resources.files` (needs an unpacked install, as pip makes).

A path given by the user (``--config my.yaml``, a scene ``.yaml`` or task ``.json``) is
read as given; :func:`shipped_path` lets a path in the repository's spelling
(``configs/smoke.yaml``) find the shipped copy when it does not exist where the user is.

Imports nothing from llftc_bench: every layer may use it.
"""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path

__all__ = ["CONFIG_DIR", "PACKAGE_DIR", "SOURCE_ROOT", "shipped_path"]

#: the folder of the imported ``llftc_bench`` package
PACKAGE_DIR = Path(__file__).resolve().parent


def _source_root() -> Path | None:
    root = PACKAGE_DIR.parent
    return root if (root / "pyproject.toml").is_file() and (root / "configs").is_dir() else None


#: the clone the package is imported from; None when it is installed (no clone around it)
SOURCE_ROOT: Path | None = _source_root()

#: the shipped presets (``*.yaml``), ``scenes/*.yaml`` and ``tasks/*.json``
CONFIG_DIR: Path = (SOURCE_ROOT / "configs" if SOURCE_ROOT is not None
                    else Path(str(files(__package__) / "configs")).resolve())


def shipped_path(path: str | Path) -> Path:
    """``path`` itself when it exists or does not start with ``configs/``; else the shipped
    file it names (``configs/smoke.yaml`` -> ``CONFIG_DIR / "smoke.yaml"``) when that exists.

    So the repository's spelling of a shipped file works from any directory, also where
    llftc_bench is installed from a wheel and no ``configs/`` folder is at hand.
    """
    p = Path(path)
    if p.exists() or p.is_absolute() or not p.parts or p.parts[0] != "configs":
        return p
    candidate = CONFIG_DIR.joinpath(*p.parts[1:])
    return candidate if candidate.exists() else p
