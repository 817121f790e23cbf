"""Command-line flags of a run: ``--config`` or ``--suite`` plus one flag per config field, then validation."""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from llftc_bench.config.fields import ConfigError
from llftc_bench.config.presets import CONFIG_DIR, DEFAULT_PRESET, load_preset, suite_preset, suites
from llftc_bench.config.schema import Config, all_leaves, build, method_sections
from llftc_bench.config.validate import choices, validate


def build_parser(method: str | None = None) -> argparse.ArgumentParser:
    """The argparse parser behind :func:`parse_cli`: ``--config`` plus one flag per field of a
    config whose method is ``method`` (a ``module:Class`` method adds its own section's flags).

    Flags keep their raw strings (``dest`` is the dotted field name) so that
    :func:`parse_cli` can report every bad value at once; booleans are ``--video`` /
    ``--no-video`` style.
    """
    leaves = all_leaves(method)  # loads a module:Class method first: choices() then lists it
    allowed_names = choices()
    preset = load_preset(DEFAULT_PRESET)
    own = {name for name, _ in method_sections(method)} - set(preset.methods)  # not in the default preset's config
    parser = argparse.ArgumentParser(
        prog="python -m llftc_bench.run", allow_abbrev=False,
        usage="python -m llftc_bench.run [--config YAML | --suite NAME] [--method NAME | --method module:Class] "
              "[FLAG VALUE ...]; --help lists every flag (with --method module:Class, its section's too)",
        description="Lifelong learning of mobile-robot task completion (LLfTC): train and test one method. "
                    "Flags override the preset given by --config; the defaults shown are those of "
                    f"{DEFAULT_PRESET.relative_to(CONFIG_DIR.parent)}, the preset used without --config.")
    parser.add_argument("--config", default=None, metavar="YAML",
                        help=f"preset to start from (default: {DEFAULT_PRESET.relative_to(CONFIG_DIR.parent)})")
    parser.add_argument("--suite", default=None, metavar="{" + ",".join(suites()) + "}",
                        help="a benchmark suite: the preset configs/suites/NAME.yaml (docs/suites.md); "
                             "not together with --config")
    groups: dict[str, argparse._ArgumentGroup] = {}
    for leaf in leaves:
        group = groups.get(leaf.section)
        if group is None:
            group = groups[leaf.section] = parser.add_argument_group(leaf.section or "run")
        default = leaf.default if leaf.section in own else leaf.get(preset)
        shown = ",".join(map(str, default)) if isinstance(default, tuple) else default
        help_text = f"{leaf.help} (default: {shown})".replace("%", "%%")
        if leaf.type is bool:
            group.add_argument(leaf.flag, dest=leaf.name, action=argparse.BooleanOptionalAction,
                               default=argparse.SUPPRESS, help=help_text)
        else:
            allowed = allowed_names.get(leaf.name)
            metavar = "{" + ",".join(allowed) + "}" if allowed else leaf.key.upper()
            group.add_argument(leaf.flag, dest=leaf.name, default=argparse.SUPPRESS, metavar=metavar,
                               help=help_text)
    return parser


def method_buffer(config: Config) -> Config:
    """``config`` with the buffer its method is defined with: for a method of
    :data:`~llftc_bench.protocol.plan.UNBOUNDED_BUFFER` (joint) ``buffer.capacity`` null
    (unbounded) unless a flag set it (then :func:`validate` refuses a bounded one), so that
    joint means one thing in every suite whatever the preset's budget for the other methods."""
    from llftc_bench.protocol.plan import UNBOUNDED_BUFFER

    source = config.sources.get("buffer.capacity", "default")
    if config.method not in UNBOUNDED_BUFFER or source.startswith("flag ") or config.buffer.capacity is None:
        return config
    return build({"buffer.capacity": None}, {"buffer.capacity": f"method {config.method} (unbounded by definition)"},
                 base=config)


def _dashed(arg: str) -> str:
    """A flag as the parser spells it, ``_`` as ``-`` (``--last_two.window`` is ``--last-two.window``,
    the field's own name); a value, or the value after ``=``, as given."""
    if not arg.startswith("--"):
        return arg
    flag, eq, value = arg.partition("=")
    return flag.replace("_", "-") + eq + value


def _method_of(argv: Sequence[str] | None, base: Config | None) -> str | None:
    """The method a command line runs, before its flags are parsed (they depend on it): its
    ``--method``, else the method of its ``--config`` or ``--suite`` preset, else ``base``'s. A bad
    preset gives None here; :func:`parse_cli` reports it."""
    pre = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    for flag in ("--config", "--suite", "--method"):
        pre.add_argument(flag, default=None)
    known, _ = pre.parse_known_args(argv)
    if known.method is not None:
        return known.method
    try:
        path = suite_preset(known.suite) if known.suite is not None else known.config
        if path is None:
            return base.method if base is not None else None
        return load_preset(path).method
    except ConfigError:
        return None


def parse_cli(argv: Sequence[str] | None = None, base: Config | None = None) -> Config:
    """The validated Config of a command line: ``--config`` preset first, then the flags.

    Without ``--config``, ``base`` is the starting point when given (``run.py --resume``
    passes the resumed run's config), else :data:`DEFAULT_PRESET`. Raises :class:`ConfigError`
    with every bad flag value and every :func:`validate` problem at once (each naming the
    flag or preset it came from); argparse itself exits (status 2) on an unknown flag or a
    missing flag argument. ``run.py`` prints the ConfigError and exits with status 2.
    """
    argv = [_dashed(a) for a in (sys.argv[1:] if argv is None else argv)]
    parser = build_parser(_method_of(argv, base))
    ns = vars(parser.parse_args(argv))
    preset, suite = ns.pop("config"), ns.pop("suite")
    if suite is not None:
        if preset is not None:
            raise ConfigError([f"--suite {suite} and --config {preset}: both name a preset; give one of them"])
        preset = suite_preset(suite)
    config = base if preset is None and base is not None else load_preset(DEFAULT_PRESET if preset is None else preset)
    by_name = {leaf.name: leaf for leaf in all_leaves(ns.get("method", config.method))}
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
    config = build(values, {name: f"flag {by_name[name].flag}" for name in values}, base=config)
    method_sections(config.method)  # the preset's module:Class method, when no flag named one
    config = method_buffer(config)
    try:
        validate(config)
    except ConfigError as e:
        problems += e.problems
    if problems:
        raise ConfigError(problems)
    return config
