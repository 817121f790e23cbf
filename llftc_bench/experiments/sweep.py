"""A sweep file (``baselines/*.yaml``) and the grid of benchmark runs it expands to.

See :mod:`llftc_bench.cli.compare` for the file's keys. :func:`load_sweep` checks the file's
shape; :func:`expand` makes one :class:`RunSpec` per (method, seed, order, protocol), each
validated by ``llftc_bench.config.parse_cli`` and named by
:func:`llftc_bench.experiments.runs.run_name`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from llftc_bench.analysis.gates import GateDeclarationError
from llftc_bench.config.fields import ConfigError
from llftc_bench.config.presets import is_suite_file, load_preset, preset_orders, suite_preset
from llftc_bench.experiments.runs import run_name
from llftc_bench.reports.suites import check_suite, leaderboard_suites
from llftc_bench.resources import shipped_path

REPO = Path(__file__).resolve().parents[2]
#: flags a sweep sets itself; a sweep file's ``flags`` may not set them
MANAGED = ("method", "protocol", "seed", "scenes", "tasks", "output", "run_name", "resume", "overwrite")
SWEEP_KEYS = ("preset", "methods", "seeds", "protocols", "orders", "flags", "suite", "variants")
#: the keys of one entry of ``variants``
VARIANT_KEYS = ("methods", "flags", "seeds")


class SweepError(ValueError):
    """An invalid sweep file or run; ``problems`` holds one line per problem."""

    def __init__(self, problems: Sequence[str]):
        self.problems = list(problems)
        super().__init__("\n  - ".join([f"{len(self.problems)} sweep problem(s):", *self.problems]))


@dataclass(frozen=True)
class Order:
    """A named task order: the scenes in order and their goal tasks (None: the preset's)."""

    name: str
    scenes: tuple[str, ...]
    tasks: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Variant:
    """More runs of a sweep: its ``methods`` on ``seeds`` (None: the sweep's) x the sweep's orders
    and protocols, with ``flags`` set over the sweep's own (e.g. another buffer selection rule)."""

    name: str
    methods: tuple[str, ...]
    flags: Mapping[str, Any]
    seeds: tuple[int, ...] | None = None


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file: the grid of runs is methods x seeds x orders x protocols, plus each variant's."""

    path: Path
    preset: Path
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    protocols: tuple[str, ...]
    orders: tuple[Order, ...]
    flags: Mapping[str, Any]
    suite: str | None = None  # the suite the sweep measures: its leaderboard gets the suite's gates
    variants: tuple[Variant, ...] = ()


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its name, grid coordinates, and its flags for ``llftc_bench.run``
    (everything but ``--output``, ``--run-name``, ``--resume``, ``--overwrite``)."""

    name: str
    method: str
    protocol: str
    seed: int
    order: str
    args: tuple[str, ...]


# ----------------------------------------------------------------------------- sweep file


def _resolve(path: str, base: Path) -> Path:
    """A path from a sweep file: absolute, else relative to the sweep file's folder, the
    current directory, the repository root or (``configs/...``) the shipped configs (the first
    that exists; else the first)."""
    p = Path(path)
    if p.is_absolute():
        return p
    candidates = [base / p, Path.cwd() / p, REPO / p, shipped_path(p)]  # the last: configs/ of a wheel
    return next((c.resolve() for c in candidates if c.exists()), candidates[0].resolve())


def _str_list(raw: Mapping, key: str, problems: list[str], where: str) -> tuple[str, ...]:
    v = raw.get(key)
    if not isinstance(v, list) or not v or not all(isinstance(x, str) and x for x in v):
        problems.append(f"{where}{key} = {v!r}: expected a non-empty list of names, e.g. {key}: [a, b]")
        return ()
    if len(set(v)) != len(v):
        problems.append(f"{where}{key} = {v!r}: a name is listed twice; list each once")
    return tuple(v)


def _seed_list(raw: Mapping, problems: list[str], where: str) -> list[int]:
    seeds = raw.get("seeds")
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)
    ):
        problems.append(f"{where}seeds = {seeds!r}: expected a non-empty list of integers, e.g. seeds: [0, 1, 2]")
        return []
    if len(set(seeds)) != len(seeds):
        problems.append(f"{where}seeds = {seeds!r}: a seed is listed twice; list each once")
    return seeds


def _flags(raw: Mapping, problems: list[str], where: str) -> dict[str, Any]:
    flags = raw.get("flags") or {}
    if not isinstance(flags, dict):
        problems.append(
            f"{where}flags = {flags!r}: expected a mapping of config names to values, "
            "e.g. flags: {{wandb: disabled, policy.lr: 0.01}}"
        )
        return {}
    for k in flags:
        if str(k).replace("-", "_") in MANAGED:
            problems.append(
                f"{where}flags.{k}: set by the sweep itself; use methods/seeds/protocols/orders "
                f"or compare's --output instead (managed: {list(MANAGED)})"
            )
    return dict(flags)


def _variants(raw: Any, problems: list[str], where: str) -> tuple[Variant, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, dict) or not raw:
        problems.append(f"{where}variants = {raw!r}: expected a mapping of variant names to "
                        "{methods: [...], flags: {...}, seeds: [...]}, e.g. variants: {reservoir: {methods: [er], "
                        "flags: {buffer.selection: reservoir}}}")
        return ()
    out = []
    for name, v in raw.items():
        w = f"{where}variants.{name}."
        if not isinstance(v, dict) or set(v) - set(VARIANT_KEYS) or "methods" not in v:
            problems.append(f"{w[:-1]} = {v!r}: expected {{methods: [...]}} with optional flags: {{...}} and "
                            f"seeds: [...] (keys {list(VARIANT_KEYS)})")
            continue
        seeds = tuple(_seed_list(v, problems, w)) if "seeds" in v else None
        out.append(Variant(str(name), _str_list(v, "methods", problems, w), _flags(v, problems, w), seeds))
    return tuple(out)


def _orders(raw_orders: Any, problems: list[str], where: str) -> list[Order]:
    """The task orders of an ``orders:`` section (a sweep file's or a suite preset's)."""
    orders: list[Order] = []
    if not isinstance(raw_orders, dict) or not raw_orders:
        problems.append(
            f"{where}orders = {raw_orders!r}: expected a mapping of order names to "
            "{scenes: [...], tasks: [...]}, e.g. orders: {default: {scenes: [kitchen, living]}}, in the sweep "
            "file or in its preset"
        )
    else:
        for name, o in raw_orders.items():
            w = f"{where}orders.{name}."
            if not isinstance(o, dict) or set(o) - {"scenes", "tasks"} or "scenes" not in o:
                problems.append(f"{w[:-1]} = {o!r}: expected {{scenes: [...]}} with an optional tasks: [...]")
                continue
            scenes = _str_list(o, "scenes", [], w) or None
            if scenes is None:
                problems.append(f"{w}scenes = {o['scenes']!r}: expected a non-empty list of scene names or paths")
                continue
            tasks = None
            if "tasks" in o:
                tasks = (
                    tuple(o["tasks"])
                    if isinstance(o["tasks"], list) and all(isinstance(t, str) and t for t in o["tasks"])
                    else None
                )
                if tasks is None or len(tasks) != len(scenes):
                    problems.append(
                        f"{w}tasks = {o['tasks']!r}: expected one task name per scene "
                        f"({len(scenes)}), or leave tasks out for the preset's"
                    )
                    continue
            orders.append(Order(str(name), scenes, tasks))
    return orders


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file; :class:`SweepError` lists every problem, naming the file.

    Only the file's shape is checked here (keys, types, that the preset exists); whether
    each run's config is valid is :func:`expand`'s job (it asks ``llftc_bench.config``).
    """
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        shipped = sorted(str(p.relative_to(REPO)) for p in (REPO / "baselines").glob("*.yaml"))
        raise SweepError([f"sweep file {str(path)!r}: no such file; shipped sweeps: {shipped}"]) from None
    except yaml.YAMLError as e:
        raise SweepError([f"sweep file {path}: not valid YAML: {e}"]) from None
    except (OSError, UnicodeDecodeError, RecursionError) as e:  # a folder, unreadable, binary
        raise SweepError([f"sweep file {path}: cannot be read ({type(e).__name__}: {e}); expected a YAML "
                          "sweep file, e.g. baselines/smoke.yaml"]) from None
    where = f"{path}: "
    if not isinstance(raw, dict):
        raise SweepError([f"{where}expected a mapping with keys {list(SWEEP_KEYS)}, got {type(raw).__name__}"])
    problems = [f"{where}unknown key {k!r}; allowed keys: {list(SWEEP_KEYS)}" for k in raw if k not in SWEEP_KEYS]
    preset = raw.get("preset")
    preset_path = Path()
    if not isinstance(preset, str) or not preset:
        problems.append(f"{where}preset = {preset!r}: expected a preset path, e.g. preset: configs/default.yaml")
    else:
        preset_path = _resolve(preset, path.parent)
        if not preset_path.is_file():
            problems.append(
                f"{where}preset = {preset!r}: no such file (looked next to the sweep file, in the "
                f"current directory and in {REPO})"
            )
    methods = _str_list(raw, "methods", problems, where)
    protocols = _str_list(raw, "protocols", problems, where)
    seeds = _seed_list(raw, problems, where)
    raw_orders = raw.get("orders")
    if raw_orders is None and preset_path.is_file():  # a suite's preset declares its orders
        try:
            raw_orders = preset_orders(preset_path)
        except ConfigError as e:
            problems += [f"{where}preset = {preset!r}: {p}" for p in e.problems]
        if raw_orders is not None:
            where = f"{preset_path}: "
    orders = _orders(raw_orders, problems, where)
    where = f"{path}: "
    flags = _flags(raw, problems, where)
    variants = _variants(raw.get("variants"), problems, where)
    suite = raw.get("suite")
    if isinstance(suite, str) and is_suite_file(suite):  # a suite file of the user's, next to the sweep file
        suite = str(_resolve(suite, path.parent))
        try:
            check_suite(suite)
        except (ConfigError, GateDeclarationError) as e:
            problems.append(f"{where}suite = {raw['suite']!r}: {e}")
    elif suite is not None and (not isinstance(suite, str) or suite not in leaderboard_suites()):
        problems.append(f"{where}suite = {suite!r}: expected one of {list(leaderboard_suites())}, or a suite "
                        "file's path ending in .yaml (or leave it out)")
    if problems:
        raise SweepError(problems)
    return Sweep(path, preset_path, methods, tuple(seeds), protocols, tuple(orders), dict(flags), suite, variants)


#: the seeds of ``compare --suite`` without ``--seeds``: those of every shipped reference comparison
SUITE_SEEDS = (0, 1, 2, 3, 4)


def suite_sweep(suite: str, methods: Sequence[str], seeds: Sequence[int] = SUITE_SEEDS,
                protocols: Sequence[str] | None = None) -> Sweep:
    """The sweep of ``compare --suite SUITE``: ``methods`` x ``seeds`` x the suite preset's orders x
    ``protocols`` (default: the preset's own ``protocol``), the preset as it is (no flags).

    ``suite`` is a shipped suite's name or a suite file's path (``.yaml``): the one file holds
    the runs' settings, their orders and the leaderboard's gates, so a suite needs no sweep file
    and may live outside the checkout. :class:`SweepError` lists every problem, naming the file.
    """
    try:
        preset = suite_preset(suite)
        raw_orders = preset_orders(preset)
        protocols = tuple(protocols) if protocols else (load_preset(preset).protocol,)
        check_suite(suite)
    except (ConfigError, GateDeclarationError) as e:
        raise SweepError(getattr(e, "problems", None) or [str(e)]) from None
    where = f"{preset}: "
    problems: list[str] = []
    methods_t = _str_list({"methods": list(methods)}, "methods", problems, "--methods: ")
    seeds_t = tuple(_seed_list({"seeds": list(seeds)}, problems, "--seeds: "))
    protocols_t = _str_list({"protocols": list(protocols)}, "protocols", problems, "--protocols: ")
    orders = _orders(raw_orders, problems, where)
    if problems:
        raise SweepError(problems)
    # a suite file is named by its resolved path, so the leaderboard (another working directory) finds it
    return Sweep(preset, preset, methods_t, seeds_t, protocols_t, tuple(orders), {},
                 str(preset) if is_suite_file(suite) else suite)


def _flag_args(name: str, value: Any) -> list[str]:
    """A config value as ``llftc_bench.run`` flags: lists comma-joined, booleans as
    ``--x``/``--no-x``, None as ``none``."""
    flag = "--" + str(name).replace("_", "-")
    if isinstance(value, bool):
        return [flag if value else "--no-" + flag[2:]]
    if value is None:
        return [flag, "none"]
    if isinstance(value, list | tuple):
        return [flag, ",".join(map(str, value))]
    return [flag, str(value)]


def expand(sweep: Sweep) -> list[RunSpec]:
    """The sweep's runs in seed-major grid order (seed, order, protocol, method; each variant's after the
    sweep's own methods of the same seed; a variant's seeds beyond the sweep's last), each
    validated by ``llftc_bench.config.parse_cli`` and named by :func:`~llftc_bench.experiments.runs.run_name`.
    Seed-major: a sweep stopped part-way has every method on the seeds it reached, so its
    leaderboard already pairs them (method-major, it had the first methods only).

    Raises :class:`SweepError` listing every invalid run (with the config's own message) and
    any two runs that would share a folder. Imports the config registries (torch, SAPIEN):
    a few seconds once.
    """
    from llftc_bench.config import ConfigError, parse_cli

    runs: list[RunSpec] = []
    problems: list[str] = []
    seen: dict[str, str] = {}
    grids = [("", sweep.methods, dict(sweep.flags), sweep.seeds)]
    grids += [(v.name, v.methods, {**sweep.flags, **v.flags}, v.seeds or sweep.seeds) for v in sweep.variants]
    cells = [(seed, order, protocol, method, variant, flags)
             for variant, methods, flags, seeds in grids
             for seed, order, protocol, method in itertools.product(seeds, sweep.orders, sweep.protocols, methods)]
    cells.sort(key=lambda c: sweep.seeds.index(c[0]) if c[0] in sweep.seeds else len(sweep.seeds) + c[0])
    for seed, order, protocol, method, variant, flags in cells:
        extra = [a for k, v in flags.items() for a in _flag_args(k, v)]
        args = [
            "--config",
            str(sweep.preset),
            "--method",
            method,
            "--protocol",
            protocol,
            "--seed",
            str(seed),
            "--scenes",
            ",".join(order.scenes),
        ]
        if order.tasks is not None:
            args += ["--tasks", ",".join(order.tasks)]
        args += extra
        label = f"method={method} seed={seed} order={order.name} protocol={protocol}" + (f" variant={variant}"
                                                                                       if variant else "")
        try:
            cfg = parse_cli(args)
        except ConfigError as e:
            problems.append(f"{label}: " + "; ".join(e.problems))
            continue
        except SystemExit:  # argparse: unknown flag (it printed the usage line to stderr)
            problems.append(
                f"{label}: llftc_bench.run rejects the flags {extra} (see the message above); "
                f"fix the sweep file's flags"
            )
            continue
        name = run_name(cfg)
        if name in seen:
            problems.append(
                f"{label} and {seen[name]} are the same run {name} (same config and seed); "
                "make the orders differ or drop one"
            )
            continue
        seen[name] = label
        runs.append(RunSpec(name, method, protocol, seed, order.name, tuple(args)))
    if problems:
        raise SweepError([f"{sweep.path}: {p}" for p in problems])
    return runs
