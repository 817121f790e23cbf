"""YAML presets: where the shipped ones are, and reading one into a :class:`~llftc_bench.config.schema.Config`."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from llftc_bench.config.fields import ConfigError
from llftc_bench.config.schema import Config
from llftc_bench.resources import CONFIG_DIR, shipped_path

#: the shipped presets, scenes and goal tasks (``configs/`` of the repository)
#: the preset :func:`~llftc_bench.config.cli.parse_cli` loads when no ``--config`` is given
DEFAULT_PRESET = CONFIG_DIR / "default.yaml"
#: the benchmark suites (``--suite NAME`` = ``--config configs/suites/NAME.yaml``; docs/suites.md)
SUITE_DIR = CONFIG_DIR / "suites"


def suites() -> list[str]:
    """The names of the shipped suites."""
    return sorted(q.stem for q in SUITE_DIR.glob("*.yaml"))


def is_suite_file(name: str) -> bool:
    """Whether ``name`` names a suite file (it ends in ``.yaml`` or ``.yml``) rather than a shipped suite."""
    return name.endswith((".yaml", ".yml"))


def suite_preset(name: str) -> Path:
    """The preset of suite ``name``: ``configs/suites/NAME.yaml`` for a shipped suite's name, the file
    itself for a path ending in ``.yaml`` (a suite is one file, which may live anywhere);
    :class:`ConfigError` listing the suites for an unknown name or naming the missing file."""
    if is_suite_file(name):
        p = Path(name).expanduser()
        if not p.is_file():
            raise ConfigError([f"--suite {name!r}: no such file; expected a suite preset (a YAML file with an "
                               f"orders: section, docs/suites.md) or one of the suites {suites()}"])
        return p.resolve()
    p = SUITE_DIR / f"{name}.yaml"
    if not p.is_file():
        raise ConfigError([f"--suite {name!r}: no such suite; the suites are {suites()} (configs/suites/), "
                           "or a suite file's path (ending in .yaml), or pass your own preset with --config"])
    return p


#: the top-level key of a suite's preset that declares its leaderboard (gates, claims, position), not a
#: setting of a run: :func:`load_preset` leaves it out, :func:`suite_leaderboard` reads it
LEADERBOARD_KEY = "leaderboard"
#: the top-level key of a suite's preset that declares its task orders (name -> {scenes, tasks}), the
#: orders its sweep file runs; not a setting of a run: :func:`load_preset` leaves it out,
#: :func:`preset_orders` reads it
ORDERS_KEY = "orders"
#: the top-level key of a suite's preset that says in one line what the suite tests (its row in the
#: suites tables of README.md and docs/suites.md, ``python -m llftc_bench.cli.suite_tables``); not a
#: setting of a run: :func:`load_preset` leaves it out, :func:`preset_description` reads it
DESCRIPTION_KEY = "description"
#: the top-level keys of a preset that are not settings of a run (out of every config and its hash)
NOT_SETTINGS = (LEADERBOARD_KEY, ORDERS_KEY, DESCRIPTION_KEY)


def _read_yaml(path: str | Path) -> Any:
    p = shipped_path(path)
    try:
        raw = yaml.safe_load(p.read_text())
    except FileNotFoundError:
        shipped = sorted(str(q.relative_to(CONFIG_DIR.parent)) for q in CONFIG_DIR.glob("*.yaml"))
        raise ConfigError([f"preset {str(path)!r}: no such file; shipped presets: {shipped}"]) from None
    except yaml.YAMLError as e:
        raise ConfigError([f"preset {p}: not valid YAML: {e}"]) from None
    except (OSError, UnicodeDecodeError, RecursionError) as e:  # a folder, unreadable, binary
        raise ConfigError([f"preset {p}: cannot be read ({type(e).__name__}: {e}); expected a YAML preset, "
                           "e.g. configs/smoke.yaml"]) from None
    return {} if raw is None else raw


def load_preset(path: str | Path) -> Config:
    """Read a YAML preset (partial nested mappings; unspecified fields keep the defaults).

    A suite's ``leaderboard:``, ``orders:`` and ``description:`` sections (:data:`NOT_SETTINGS`) are
    not settings and are left out. Raises :class:`ConfigError` naming the file for a missing file, invalid YAML, an
    unknown key or a wrong type. Values are not range-checked here: call :func:`validate`.
    """
    raw = _read_yaml(path)
    if isinstance(raw, dict):
        raw = {k: v for k, v in raw.items() if k not in NOT_SETTINGS}
    return Config.from_dict(raw, source=str(path))


def suite_leaderboard(name: str) -> Any:
    """Suite ``name``'s ``leaderboard:`` section as written (None when absent); read by :mod:`llftc_bench.reports.suites`."""
    raw = _read_yaml(suite_preset(name))
    return raw.get(LEADERBOARD_KEY) if isinstance(raw, dict) else None


def preset_orders(path: str | Path) -> Any:
    """The ``orders:`` section of the preset at ``path`` as written (None when absent); read by
    :func:`llftc_bench.experiments.sweep.load_sweep` for a sweep file without orders of its own."""
    raw = _read_yaml(path)
    return raw.get(ORDERS_KEY) if isinstance(raw, dict) else None


def preset_description(path: str | Path) -> Any:
    """The ``description:`` of the preset at ``path`` as written (None when absent)."""
    raw = _read_yaml(path)
    return raw.get(DESCRIPTION_KEY) if isinstance(raw, dict) else None
