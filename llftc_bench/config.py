"""Typed run configuration: nested frozen dataclasses, YAML presets, CLI flags, validation.

One :class:`Config` describes a run. It comes from, in order of precedence (later wins):

1. the dataclass defaults below (the paper's numbers where the paper gives one),
2. a YAML preset (``configs/default.yaml``, ``configs/paper.yaml``, ``configs/smoke.yaml``
   or your own): nested mappings mirroring the dataclasses, partial (a field it leaves
   out keeps its default), every key checked,
3. command-line flags: ``--method gem --epochs 3`` for top-level fields and dotted flags
   generated from the dataclasses for nested ones (``--policy.lr 0.01``,
   ``--agem.sample-size 64``, ``--ewc.lambda 10``).

:func:`parse_cli` does all three and then :func:`validate`; with no ``--config`` it loads
``configs/default.yaml`` (:data:`DEFAULT_PRESET`), so ``python -m llftc_bench.run
--method gem`` is the few-minutes CPU run and ``--config configs/paper.yaml`` is Table 1.

External names: a field's name in YAML, in :meth:`Config.to_dict` and in problem messages
is its dataclass name, except ``ewc.lambda_`` which is ``ewc.lambda`` everywhere outside
Python (``lambda`` is a Python keyword). Flags use the same names with ``-`` for ``_``.

Every value remembers where it came from (``Config.sources``: dotted name -> the preset
file or the flag), and :class:`ConfigError` lists every problem at once, each with the
field, the value, what is allowed and that source.

Importing this module is light (standard library and PyYAML); the registries that the
validation checks against (``METHODS``, ``FEATURE_SETS``, ``INITIAL_POLICIES``,
``NAV_BACKENDS``/``GRASP_MODES``, the scene files and goal tasks) are imported when
:func:`validate` or :func:`build_parser` first runs, since some of them import torch,
SAPIEN and ManiSkill.
"""
from __future__ import annotations

import argparse
import dataclasses
import difflib
import hashlib
import json
import math
import typing
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from llftc_bench.resources import CONFIG_DIR, shipped_path

#: the preset :func:`parse_cli` loads when no ``--config`` is given
DEFAULT_PRESET = CONFIG_DIR / "default.yaml"
#: the task protocols (DESIGN.md "Vocabulary"): cyclic = the paper, sequential = classic CL
PROTOCOLS = ("cyclic", "sequential")
#: wandb modes (``disabled`` logs CSV only)
WANDB_MODES = ("offline", "online", "disabled")
#: pi_theta optimizers; must match what ``llftc_bench.methods.base.Method`` accepts
OPTIMIZERS = ("sgd", "adam")
#: the shipped scenes in the benchmark's task order (DESIGN.md)
PAPER_SCENES = ("kitchen", "kitchen_island", "dining", "living", "studio")


class ConfigError(ValueError):
    """One or more invalid config values; ``problems`` holds one line per problem."""

    def __init__(self, problems: Sequence[str]):
        self.problems = list(problems)
        n = len(self.problems)
        super().__init__(f"{n} config problem{'s' if n != 1 else ''}:\n  - " + "\n  - ".join(self.problems))


def _f(default: Any, help: str, *, cli: str | None = None, results: bool = True) -> Any:
    """A dataclass field with its one-line docstring (``help``, shown by ``--help``).

    ``cli``: the external name when the attribute name cannot be used (``lambda``).
    ``results``: False for fields that cannot change a run's numbers (left out of :func:`config_hash`).
    """
    return field(default=default, metadata={"help": help, "cli": cli, "results": results})


@dataclass(frozen=True)
class EnvConfig:
    """The discrete action layer and perception of ``LLfTCEnv`` (see ``llftc_bench/envs``)."""

    navigation: str = _f("teleport", "base motion: teleport (collision-checked poses, ~10x faster) or physical; both PhysX")
    grasp: str = _f("magic", "grasp: magic (a drive holds the object) or physical (IK + friction)")
    max_actions: int = _f(200, "discrete actions per episode before it counts as failed (paper: 200)")
    move_step: float = _f(0.25, "MoveAhead/MoveBack distance in metres (AI2-THOR: 0.25)")
    rotate_degrees: float = _f(90.0, "RotateLeft/RotateRight angle in degrees")
    look_degrees: float = _f(30.0, "LookUp/LookDown head tilt step in degrees")
    visibility_distance: float = _f(1.5, "metres within which an object can be visible (AI2-THOR: 1.5)")
    interaction_distance: float = _f(1.0, "metres from the shoulder within which an object is reachable (arm reach)")


@dataclass(frozen=True)
class PolicyConfig:
    """The initial policy pi and the learned policy pi_theta (an MLP) with its optimizer."""

    initial: str = _f("rrt", "initial policy pi: rrt (the paper's text) or random (the paper's code)")
    features: str = _f("default", "pi_theta's input features: default (x, y, z, heading) or paper (x, y, z), ...")
    hidden: tuple[int, ...] = _f((100, 100), "hidden layer widths of pi_theta (paper: 100, 100)")
    lr: float = _f(0.001, "learning rate (paper: 0.001)")
    optimizer: str = _f("adam", "optimizer: adam or sgd (the paper's GEM reference)")
    steps: int = _f(20, "gradient steps per update (one update per training episode)")
    batch_size: int | None = _f(None, "entries per gradient step; none = all train entries (the paper)")


@dataclass(frozen=True)
class BufferConfig:
    """The one shared replay buffer of (s, a, B) entries."""

    capacity: int = _f(300, "entries kept after each episode, the lowest B across all tasks (paper: 300)")


@dataclass(frozen=True)
class GEMConfig:
    """GEM's projection (``llftc_bench/methods/gem.py``)."""

    memory_strength: float = _f(0.5, "QP margin, the weight of past tasks' gradients, >= 0 (paper: 0.5)")
    eps: float = _f(1e-3, "regularisation added to G G^T in the dual QP, >= 0 (GEM reference: 1e-3)")


@dataclass(frozen=True)
class EWCConfig:
    """EWC's penalty (``llftc_bench/methods/ewc.py``; ``ewc_online`` uses gamma)."""

    lambda_: float = _f(100.0, "penalty weight, >= 0", cli="lambda")
    gamma: float = _f(1.0, "online EWC's decay of the running Fisher, in [0, 1] (1 = no decay)")


@dataclass(frozen=True)
class AGEMConfig:
    """A-GEM's reference gradient (``llftc_bench/methods/agem.py``)."""

    sample_size: int = _f(256, "past-task entries sampled for the reference gradient (A-GEM paper: 256)")


@dataclass(frozen=True)
class EvalConfig:
    """When and how often the test episodes run (they fill the R and A matrices)."""

    test_episodes: int = _f(1, "test episodes per task per test point")
    seed_offset: int = _f(100000, "test episode seeds are seed + seed_offset + i, apart from training seeds")
    every_cycle: bool = _f(False, "test after every task of every epoch; off = after each task of the first pass + the end")


@dataclass(frozen=True)
class Config:
    """One run: the method, the task sequence and protocol, and every hyperparameter."""

    method: str = _f("gem", "continual-learning method, a name in llftc_bench.methods.METHODS")
    protocol: str = _f("cyclic", "cyclic (the paper: each epoch visits every task) or sequential (all epochs of a task, then the next)")
    epochs: int = _f(10, "passes over the task sequence (paper: 10)")
    scenes: tuple[str, ...] = _f(PAPER_SCENES, "scenes in task order: shipped names (configs/scenes) or .yaml paths")
    tasks: tuple[str, ...] = _f(("pickup_apple",) * 5, "goal task per scene: names in configs/tasks or .json paths")
    seed: int = _f(0, "the one seed everything is seeded from", results=False)
    output: str = _f("runs", "directory under which the run directory is made", results=False)
    run_name: str | None = _f(None, "run directory name; none = generated by the runner", results=False)
    wandb: str = _f("offline", "wandb mode: offline, online or disabled (CSV is always written)", results=False)
    checkpoint_every: int = _f(1, "save a checkpoint every this many training episodes", results=False)
    video: bool = _f(False, "record videos of the test episodes", results=False)
    resume: str | None = _f(None, "run directory to resume from its last checkpoint; none = a fresh run", results=False)
    overwrite: bool = _f(False, "replace an existing run directory of the same name", results=False)
    env: EnvConfig = field(default_factory=EnvConfig, metadata={"help": "environment"})
    policy: PolicyConfig = field(default_factory=PolicyConfig, metadata={"help": "policies"})
    buffer: BufferConfig = field(default_factory=BufferConfig, metadata={"help": "shared buffer"})
    gem: GEMConfig = field(default_factory=GEMConfig, metadata={"help": "GEM"})
    ewc: EWCConfig = field(default_factory=EWCConfig, metadata={"help": "EWC"})
    agem: AGEMConfig = field(default_factory=AGEMConfig, metadata={"help": "A-GEM"})
    eval: EvalConfig = field(default_factory=EvalConfig, metadata={"help": "testing"})
    #: where each value was set (dotted external name -> preset path or flag); not part of
    #: equality, to_dict or the hash
    sources: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False,
                                       metadata={"help": "where each value was set", "internal": True})

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready nested dict with external names (tuples as lists); inverse of :meth:`from_dict`."""
        out: dict[str, Any] = {}
        for leaf in _leaves():
            section = out.setdefault(leaf.section, {}) if leaf.section else out
            value = leaf.get(self)
            section[leaf.key] = list(value) if isinstance(value, tuple) else value
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], source: str = "dict") -> Config:
        """Build a Config from a (partial) nested mapping; missing fields keep their defaults.

        Checks keys and types only (:class:`ConfigError` lists every unknown key and wrong
        type, naming ``source``); the allowed values are :func:`validate`'s job.
        """
        problems: list[str] = []
        values: dict[str, Any] = {}
        if not isinstance(d, Mapping):
            raise ConfigError([f"{source}: expected a mapping of fields (e.g. method: gem), got {_short(d)}"])
        leaves = {leaf.name: leaf for leaf in _leaves()}
        sections = {leaf.section for leaf in leaves.values() if leaf.section}
        for key, value in d.items():
            if key in sections:
                if not isinstance(value, Mapping):
                    problems.append(f"{key} = {_short(value)} (from {source}): expected a mapping of "
                                    f"{key}.* fields, e.g. {key}: {{{_first_key(leaves, key)}: ...}}")
                    continue
                items = [(f"{key}.{k}", v) for k, v in value.items()]
            else:
                items = [(str(key), value)]
            for name, v in items:
                if name == "ewc.lambda_":  # accept the Python attribute name too
                    name = "ewc.lambda"
                if name not in leaves:
                    problems.append(_unknown_key(name, source, leaves))
                    continue
                try:
                    values[name] = leaves[name].coerce(v)
                except ValueError as e:
                    problems.append(f"{name} = {_short(v)} (from {source}): {e}")
        if problems:
            raise ConfigError(problems)
        return _build(values, {name: source for name in values})


# ----------------------------------------------------------------------------- fields


@dataclass(frozen=True)
class _Leaf:
    """One scalar field of the config tree: ``section`` ("" for top level) + ``attr``."""

    section: str
    attr: str
    key: str  # external name within its section
    type: Any
    help: str
    results: bool

    @property
    def name(self) -> str:
        """The dotted external name: ``policy.lr``, ``ewc.lambda``, ``method``."""
        return f"{self.section}.{self.key}" if self.section else self.key

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")

    def get(self, config: Config) -> Any:
        return getattr(getattr(config, self.section) if self.section else config, self.attr)

    def coerce(self, value: Any) -> Any:
        """A YAML/JSON value as this field's type; ValueError says what was expected."""
        return _coerce(value, self.type)

    def parse(self, text: str) -> Any:
        """A command-line string as this field's type; ValueError says what was expected."""
        return _coerce(_from_text(text, self.type), self.type)


def _fields_of(cls: type) -> Iterator[tuple[dataclasses.Field, Any]]:
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.metadata.get("internal"):
            yield f, hints[f.name]


def _leaves() -> list[_Leaf]:
    """Every scalar field, top-level first, then each section in declaration order."""
    top, nested = [], []
    for f, tp in _fields_of(Config):
        if dataclasses.is_dataclass(tp):
            for g, gtp in _fields_of(tp):
                nested.append(_Leaf(f.name, g.name, g.metadata.get("cli") or g.name, gtp,
                                    g.metadata["help"], g.metadata.get("results", True)))
        else:
            top.append(_Leaf("", f.name, f.metadata.get("cli") or f.name, tp, f.metadata["help"],
                             f.metadata.get("results", True)))
    return top + nested


def _build(values: Mapping[str, Any], sources: Mapping[str, str], base: Config | None = None) -> Config:
    """``base`` (default: the defaults) with ``values`` (dotted name -> typed value) replaced."""
    base = base or Config()
    by_name = {leaf.name: leaf for leaf in _leaves()}
    top: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for name, value in values.items():
        leaf = by_name[name]
        if leaf.section:
            nested.setdefault(leaf.section, {})[leaf.attr] = value
        else:
            top[leaf.attr] = value
    for section, kwargs in nested.items():
        top[section] = dataclasses.replace(getattr(base, section), **kwargs)
    return dataclasses.replace(base, **top, sources={**base.sources, **sources})


def _short(value: Any) -> str:
    """A value as messages show it: tuples as the lists a user writes, long values cut."""
    text = repr(list(value) if isinstance(value, tuple) else value)
    return text if len(text) <= 200 else text[:197] + "..."


def _first_key(leaves: Mapping[str, _Leaf], section: str) -> str:
    return next(leaf.key for leaf in leaves.values() if leaf.section == section)


def _unknown_key(name: str, source: str, leaves: Mapping[str, _Leaf]) -> str:
    section = name.rsplit(".", 1)[0] if "." in name else ""
    allowed = [leaf.key for leaf in leaves.values() if leaf.section == section]
    if not section:
        allowed += sorted({leaf.section for leaf in leaves.values() if leaf.section})
    close = difflib.get_close_matches(name.rsplit(".", 1)[-1], allowed, n=1)
    elsewhere = [leaf.name for leaf in leaves.values() if leaf.key == name.rsplit(".", 1)[-1]]
    hint = f"; did you mean {close[0]!r}?" if close else f"; did you mean {elsewhere[0]!r}?" if elsewhere else ""
    where = f"in section {section!r}" if section else "at the top level"
    return f"{name}: unknown key (from {source}){hint} allowed keys {where}: {allowed}"


def _type_name(tp: Any) -> str:
    if tp is type(None):
        return "none"
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        return "a list of " + {str: "strings", int: "integers", float: "numbers"}.get(args[0], str(args[0]))
    if args:  # X | None
        return " or ".join(_type_name(a) for a in args)
    return {str: "a string", int: "an integer", float: "a number", bool: "true or false"}.get(tp, str(tp))


def _coerce(value: Any, tp: Any) -> Any:
    """Check ``value`` against ``tp`` (str, int, float, bool, tuple[X, ...], X | None)."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        if not isinstance(value, list | tuple):
            raise ValueError(f"expected {_type_name(tp)}, e.g. [{_example(args[0])}, {_example(args[0])}]")
        return tuple(_coerce(v, args[0]) for v in value)
    if args:  # Optional
        if value is None:
            return None
        return _coerce(value, next(a for a in args if a is not type(None)))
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


def _from_text(text: str, tp: Any) -> Any:
    """A flag's string as a Python value of ``tp``'s shape (then :func:`_coerce` checks it)."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple:
        items = [t.strip() for t in text.split(",")]
        if any(not t for t in items):
            raise ValueError(f"expected comma-separated values without empty items, e.g. "
                             f"{_example(args[0])},{_example(args[0])}")
        return [_from_text(t, args[0]) for t in items]
    if args:  # Optional
        if text.strip().lower() in ("none", "null"):
            return None
        return _from_text(text, next(a for a in args if a is not type(None)))
    try:
        if tp is int:
            return int(text)
        if tp is float:
            return float(text)
    except ValueError:
        raise ValueError(f"expected {_type_name(tp)}") from None
    return text


# ----------------------------------------------------------------------------- presets


def load_preset(path: str | Path) -> Config:
    """Read a YAML preset (partial nested mappings; unspecified fields keep the defaults).

    Raises :class:`ConfigError` naming the file for a missing file, invalid YAML, an
    unknown key or a wrong type. Values are not range-checked here: call :func:`validate`.
    """
    p = shipped_path(path)
    try:
        raw = yaml.safe_load(p.read_text())
    except FileNotFoundError:
        shipped = sorted(str(q.relative_to(CONFIG_DIR.parent)) for q in CONFIG_DIR.glob("*.yaml"))
        raise ConfigError([f"preset {str(path)!r}: no such file; shipped presets: {shipped}"]) from None
    except yaml.YAMLError as e:
        raise ConfigError([f"preset {p}: not valid YAML: {e}"]) from None
    return Config.from_dict({} if raw is None else raw, source=str(path))


# ----------------------------------------------------------------------------- CLI


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser behind :func:`parse_cli`: ``--config`` plus one flag per field.

    Flags keep their raw strings (``dest`` is the dotted field name) so that
    :func:`parse_cli` can report every bad value at once; booleans are ``--video`` /
    ``--no-video`` style.
    """
    choices = _choices()
    preset = load_preset(DEFAULT_PRESET)
    parser = argparse.ArgumentParser(
        prog="python -m llftc_bench.run", allow_abbrev=False,
        description="Lifelong learning of mobile-robot task completion (LLfTC): train and test one method. "
                    "Flags override the preset given by --config; the defaults shown are those of "
                    f"{DEFAULT_PRESET.relative_to(CONFIG_DIR.parent)}, the preset used without --config.")
    parser.add_argument("--config", default=None, metavar="YAML",
                        help=f"preset to start from (default: {DEFAULT_PRESET.relative_to(CONFIG_DIR.parent)})")
    groups: dict[str, argparse._ArgumentGroup] = {}
    for leaf in _leaves():
        group = groups.get(leaf.section)
        if group is None:
            group = groups[leaf.section] = parser.add_argument_group(leaf.section or "run")
        default = leaf.get(preset)
        shown = ",".join(map(str, default)) if isinstance(default, tuple) else default
        help_text = f"{leaf.help} (default: {shown})".replace("%", "%%")
        if leaf.type is bool:
            group.add_argument(leaf.flag, dest=leaf.name, action=argparse.BooleanOptionalAction,
                               default=argparse.SUPPRESS, help=help_text)
        else:
            allowed = choices.get(leaf.name)
            metavar = "{" + ",".join(allowed) + "}" if allowed else leaf.key.upper()
            group.add_argument(leaf.flag, dest=leaf.name, default=argparse.SUPPRESS, metavar=metavar,
                               help=help_text)
    return parser


def parse_cli(argv: Sequence[str] | None = None, base: Config | None = None) -> Config:
    """The validated Config of a command line: ``--config`` preset first, then the flags.

    Without ``--config``, ``base`` is the starting point when given (``run.py --resume``
    passes the resumed run's config), else :data:`DEFAULT_PRESET`. Raises :class:`ConfigError`
    with every bad flag value and every :func:`validate` problem at once (each naming the
    flag or preset it came from); argparse itself exits (status 2) on an unknown flag or a
    missing flag argument. ``run.py`` prints the ConfigError and exits with status 2.
    """
    parser = build_parser()
    ns = vars(parser.parse_args(argv))
    preset = ns.pop("config")
    config = base if preset is None and base is not None else load_preset(DEFAULT_PRESET if preset is None else preset)
    by_name = {leaf.name: leaf for leaf in _leaves()}
    problems: list[str] = []
    values: dict[str, Any] = {}
    for name, raw in ns.items():
        leaf = by_name[name]
        if leaf.type is bool:
            values[name] = raw
            continue
        try:
            values[name] = leaf.parse(raw)
        except ValueError as e:
            problems.append(f"{name} = {raw!r} (from flag {leaf.flag}): {e}")
    config = _build(values, {name: f"flag {by_name[name].flag}" for name in values}, base=config)
    try:
        validate(config)
    except ConfigError as e:
        problems += e.problems
    if problems:
        raise ConfigError(problems)
    return config


# ----------------------------------------------------------------------------- validation


def _choices() -> dict[str, list[str]]:
    """The allowed names per field, from the registries that own them (imported lazily:
    ``llftc_bench.sim.executor`` imports SAPIEN, the others torch)."""
    from llftc_bench.llftc.features import FEATURE_SETS
    from llftc_bench.llftc.initial_policy import INITIAL_POLICIES
    from llftc_bench.methods import METHODS
    from llftc_bench.sim.executor import GRASP_MODES, NAV_BACKENDS

    return {"method": list(METHODS), "protocol": list(PROTOCOLS), "wandb": list(WANDB_MODES),
            "env.navigation": list(NAV_BACKENDS), "env.grasp": list(GRASP_MODES),
            "policy.initial": list(INITIAL_POLICIES), "policy.features": list(FEATURE_SETS),
            "policy.optimizer": list(OPTIMIZERS)}


def validate(config: Config) -> None:
    """Raise :class:`ConfigError` listing every invalid value of ``config`` at once.

    Each problem names the dotted field, the value, what is allowed and where the value
    came from (``config.sources``, else "default"). Scenes are loaded from their layout
    files and each goal task is checked against its scene's objects (``validate_task``).
    """
    from llftc_bench.env.llftc_env import scene_objects  # imports ManiSkill
    from llftc_bench.env.tasks import TaskError, load_task, task_path, validate_task
    from llftc_bench.sim.layout import LayoutError, load_layout, shipped_scenes

    problems: list[str] = []
    leaves = {leaf.name: leaf for leaf in _leaves()}
    missing = object()

    def bad(name: str, expected: str, value: Any = missing, *, index: int | None = None) -> None:
        v = leaves[name].get(config) if value is missing else value
        at = name if index is None else f"{name}[{index}]"
        problems.append(f"{at} = {_short(v)} (from {config.sources.get(name, 'default')}): {expected}")

    # only a Config built in Python can hold a wrong type (from_dict and parse_cli coerce);
    # the range checks below need the types, so wrong types are reported on their own
    mistyped = set()
    for name, leaf in leaves.items():
        try:
            leaf.coerce(leaf.get(config))
        except ValueError as e:
            bad(name, str(e))
            mistyped.add(name)
    if mistyped:
        raise ConfigError(problems)

    for name, allowed in _choices().items():
        value = leaves[name].get(config)
        if value not in allowed:
            close = difflib.get_close_matches(str(value), allowed, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            bad(name, f"expected one of {allowed}{hint}")

    def at_least(name: str, low: int | float, note: str = "") -> None:
        value = leaves[name].get(config)
        if not (value >= low and math.isfinite(value)):
            bad(name, f"expected a finite number >= {low}{note}")

    def in_range(name: str, low: float, high: float, low_open: bool, note: str = "") -> None:
        value = leaves[name].get(config)
        if not ((low < value if low_open else low <= value) and value <= high):
            bad(name, f"expected {'(' if low_open else '['}{low}, {high}]{note}")

    at_least("epochs", 1, " (paper: 10)")
    at_least("seed", 0)
    at_least("checkpoint_every", 1, " (training episodes between checkpoints)")
    at_least("env.max_actions", 1, " (paper: 200)")
    in_range("env.move_step", 0, 1.0, True, " metres (AI2-THOR: 0.25)")
    in_range("env.rotate_degrees", 0, 180, True, " degrees")
    in_range("env.look_degrees", 0, 90, True, " degrees")
    for name in ("env.visibility_distance", "env.interaction_distance"):
        if not (leaves[name].get(config) > 0 and math.isfinite(leaves[name].get(config))):
            bad(name, "expected a positive finite distance in metres")
    if not (config.policy.lr > 0 and math.isfinite(config.policy.lr)):
        bad("policy.lr", "expected a positive finite learning rate, e.g. 0.001 (paper)")
    if not config.policy.hidden or any(h < 1 for h in config.policy.hidden):
        bad("policy.hidden", "expected one or more layer widths >= 1, e.g. [100, 100] (paper)")
    at_least("policy.steps", 1, " (gradient steps per update)")
    if config.policy.batch_size is not None and config.policy.batch_size < 1:
        bad("policy.batch_size", "expected an integer >= 1, or none for all entries")
    at_least("buffer.capacity", 1, " (paper: 300)")
    at_least("gem.memory_strength", 0, ", i.e. in [0, inf) (paper: 0.5)")
    at_least("gem.eps", 0, " (GEM reference: 1e-3)")
    at_least("ewc.lambda", 0)
    in_range("ewc.gamma", 0, 1, False, " (1 = no decay)")
    at_least("agem.sample_size", 1, " (A-GEM paper: 256)")
    at_least("eval.test_episodes", 1)
    at_least("eval.seed_offset", 1, " (0 would reuse the training seeds)")
    if not config.output:
        bad("output", "expected a directory path, e.g. runs")
    if config.run_name is not None and (not config.run_name or "/" in config.run_name or config.run_name in (".", "..")):
        bad("run_name", "expected a directory name without '/', or none for a generated one")
    if config.resume is not None and not Path(config.resume).is_dir():
        bad("resume", "expected an existing run directory to resume from, or none for a fresh run")
    if config.resume is not None and config.overwrite:
        bad("overwrite", f"cannot be true together with resume = {config.resume!r}: overwriting would delete "
                         "the run being resumed; drop one of them")

    layouts: list[Any] = []
    if not config.scenes:
        bad("scenes", f"expected at least one scene, e.g. {','.join(PAPER_SCENES)}")
    for i, scene in enumerate(config.scenes):
        try:
            layouts.append(load_layout(scene))
        except LayoutError as e:
            layouts.append(None)
            detail = (f"unknown scene; shipped scenes: {shipped_scenes()}, or the path of a scene .yaml file"
                      if not str(scene).endswith((".yaml", ".yml")) or not Path(scene).exists() else str(e))
            bad("scenes", detail, scene, index=i)
    if len(config.tasks) != len(config.scenes):
        bad("tasks", f"expected one goal task per scene: {len(config.tasks)} task(s) for "
                     f"{len(config.scenes)} scene(s) {list(config.scenes)} "
                     f"(scenes from {config.sources.get('scenes', 'default')})")
    for i, name in enumerate(config.tasks):
        try:
            task = load_task(task_path(name))
        except TaskError as e:
            shipped = sorted(p.stem for p in task_path("x").parent.glob("*.json"))
            detail = f"unknown goal task; shipped tasks: {shipped}, or the path of a .json file"
            bad("tasks", detail if "does not exist" in str(e) else str(e), name, index=i)
            continue
        layout = layouts[i] if i < len(layouts) else None
        if layout is None:
            continue
        try:
            validate_task(task, layout.name, scene_objects(layout))
        except TaskError as e:
            fits = " ".join(str(e).splitlines()[1:]).strip()
            bad("tasks", f"does not fit scene {layout.name!r} (scenes[{i}]): {fits}", name, index=i)
    if problems:
        raise ConfigError(problems)


# ----------------------------------------------------------------------------- hash


def config_hash(config: Config) -> str:
    """12 hex characters identifying everything that can change a run's numbers.

    Left out (``results=False`` fields): seed, output, run_name, wandb, checkpoint_every,
    video, resume, overwrite; and the ORDER of the (scene, task) sequence: the same tasks
    in another order hash alike, so the leaderboard averages a method over seeds and task
    orders and counts both (:func:`order_id` tells the orders apart). Runs with one hash are
    replicates. Scenes and tasks enter by name or path, not by file content.
    """
    d = config.to_dict()
    for leaf in _leaves():
        if not leaf.results:
            (d[leaf.section] if leaf.section else d).pop(leaf.key)
    d["scenes"], d["tasks"] = "unordered", sorted(zip(config.scenes, config.tasks, strict=False))
    blob = json.dumps(d, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def order_id(config: Config) -> str:
    """4 hex characters of the (scene, task) order, which :func:`config_hash` leaves out."""
    blob = json.dumps([list(config.scenes), list(config.tasks)])
    return hashlib.sha256(blob.encode()).hexdigest()[:4]


__all__ = ["AGEMConfig", "BufferConfig", "CONFIG_DIR", "Config", "ConfigError", "DEFAULT_PRESET", "EWCConfig",
           "EnvConfig", "EvalConfig", "GEMConfig", "OPTIMIZERS", "PAPER_SCENES", "PROTOCOLS", "PolicyConfig",
           "WANDB_MODES", "build_parser", "config_hash", "order_id", "load_preset", "parse_cli", "validate"]
