"""Validation of a whole :class:`~llftc_bench.config.schema.Config`: every problem at once.

The registries the values are checked against (method names, feature sets, initial
policies, selection rules, navigation and grasp backends, scene files and goal tasks) are
imported when :func:`validate` or :func:`choices` first runs. None of them imports torch,
SAPIEN or ManiSkill (the classes they name are imported on first use,
:class:`~llftc_bench.registry.LazyRegistry`), so a command refuses bad input in a
fraction of a second; ``tests/test_config.py`` checks it.
"""
from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any

from llftc_bench.config.fields import ConfigError, short
from llftc_bench.config.schema import Config, all_leaves
from llftc_bench.config.sections import OPTIMIZERS, PAPER_SCENES, WANDB_MODES


def not_a_folder(path: str | Path) -> Path | None:
    """The first of ``path`` and its parents that exists and is not a folder (then
    ``path`` cannot be made a folder), or None."""
    p = Path(path)
    for q in (p, *p.parents):
        if q.exists() or q.is_symlink():
            return None if q.is_dir() else q
    return None


def choices() -> dict[str, list[str]]:
    """The allowed names per field, from the registries that own them."""
    from llftc_bench.env.start import START_MODES
    from llftc_bench.llftc.registry import FEATURE_SETS, INITIAL_POLICIES, SELECTIONS
    from llftc_bench.protocol.plan import method_names
    from llftc_bench.protocol.schedule import PROTOCOLS, SIDE_ROWS
    from llftc_bench.sim.robot.backends import GRASP_BACKENDS, NAVIGATION_BACKENDS

    return {"method": method_names(), "protocol": list(PROTOCOLS), "wandb": list(WANDB_MODES),
            "env.navigation": list(NAVIGATION_BACKENDS), "env.grasp": list(GRASP_BACKENDS),
            "policy.initial": list(INITIAL_POLICIES), "policy.features": list(FEATURE_SETS),
            "policy.optimizer": list(OPTIMIZERS), "eval.start": list(START_MODES),
            "env.train_start": list(START_MODES),
            "eval.side_rows": list(SIDE_ROWS), "buffer.selection": list(SELECTIONS)}


def validate(config: Config) -> None:
    """Raise :class:`ConfigError` listing every invalid value of ``config`` at once.

    Each problem names the dotted field, the value, what is allowed and where the value
    came from (``config.sources``, else "default"). Scenes are loaded from their layout
    files and each goal task is checked against its scene's objects (``validate_goal``).
    """
    from llftc_bench.sim.goals import GoalError, goal_file, load_goal, validate_goal
    from llftc_bench.sim.scene.layout import LayoutError, load_layout, scene_objects, shipped_scenes

    problems: list[str] = []
    leaves = {leaf.name: leaf for leaf in all_leaves(config.method)}
    missing = object()

    def bad(name: str, expected: str, value: Any = missing, *, index: int | None = None) -> None:
        v = leaves[name].get(config) if value is missing else value
        at = name if index is None else f"{name}[{index}]"
        problems.append(f"{at} = {short(v)} (from {config.sources.get(name, 'default')}): {expected}")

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

    for name, allowed in choices().items():
        value = leaves[name].get(config)
        if value not in allowed:
            close = difflib.get_close_matches(str(value), allowed, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            other = " or module.path:ClassName (a Method subclass of your own)" if name == "method" else ""
            bad(name, f"expected one of {allowed}{other}{hint}")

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
    if config.eval.max_actions is not None:
        at_least("eval.max_actions", 1, " (the test budget; null: env.max_actions)")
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
    if not (math.isfinite(config.policy.max_loss) and config.policy.max_loss > 0):
        bad("policy.max_loss", "expected a positive finite loss bound, e.g. 1e6 (the default); a larger one only "
                               "lets a diverging run go on longer")
    from llftc_bench.protocol.plan import UNBOUNDED_BUFFER
    if config.buffer.capacity is not None:
        at_least("buffer.capacity", 1, ", a positive number of entries (paper: 300), or null for unbounded")
        if config.method in UNBOUNDED_BUFFER:
            bad("buffer.capacity", f"method {config.method} trains on every pair of every task seen so far, so its "
                                   "buffer is unbounded: expected null; drop the flag (a preset's capacity does "
                                   "not apply to it)")
    from llftc_bench.llftc.registry import SELECTIONS
    # the rule's class (torch) is imported only for a capacity below the number of tasks
    if (not config.buffer.per_task and config.buffer.capacity is not None
            and 1 <= config.buffer.capacity < len(config.scenes)
            and config.buffer.selection in SELECTIONS and SELECTIONS[config.buffer.selection].balanced):
        bad("buffer.capacity", f"selection {config.buffer.selection!r} splits the capacity into equal quotas over the "
                               f"{len(config.scenes)} tasks, so it needs at least one entry per task: expected >= "
                               f"{len(config.scenes)}; raise buffer.capacity, set buffer.per_task, or use selection b or reservoir")
    for name, value in (("gem.memory_batch", config.gem.memory_batch), ("er.replay_batch", config.er.replay_batch)):
        if value is not None and value < 1:
            bad(name, "expected an integer >= 1, or none for every entry")
    at_least("gem.memory_strength", 0, ", i.e. in [0, inf) (paper: 0.5)")
    at_least("gem.eps", 0, " (GEM reference: 1e-3)")
    at_least("ewc.lambda", 0)
    in_range("ewc.gamma", 0, 1, False, " (1 = no decay)")
    at_least("agem.sample_size", 1, " (A-GEM paper: 256)")
    at_least("derpp.alpha", 0, ", i.e. in [0, inf) (Mammoth: 0.1-0.3)")
    at_least("derpp.beta", 0, ", i.e. in [0, inf) (Mammoth: 0.5)")
    if config.derpp.memory_batch is not None and config.derpp.memory_batch < 1:
        bad("derpp.memory_batch", "expected an integer >= 1, or none for policy.batch_size")
    at_least("gdumb.steps", 1, " (optimizer steps on the memory before each test row)")
    at_least("lwf.lambda", 0, ", i.e. in [0, inf) (Li and Hoiem: 1)")
    if not (config.lwf.temperature > 0 and math.isfinite(config.lwf.temperature)):
        bad("lwf.temperature", "expected a finite number > 0, i.e. in (0, inf) (Li and Hoiem: 2)")
    at_least("eval.test_episodes", 1)
    at_least("eval.seed_offset", 1, " (0 would reuse the training seeds)")
    if not config.output:
        bad("output", "expected a directory path, e.g. runs")
    elif config.resume is None and (blocker := not_a_folder(config.output)) is not None:
        bad("output", f"{blocker} is a file, not a folder: expected the folder that holds run folders "
                      "(created when missing), e.g. runs. Fix: pass another --output")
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
            task = load_goal(goal_file(name))
        except GoalError as e:
            shipped = sorted(p.stem for p in goal_file("x").parent.glob("*.json"))
            detail = f"unknown goal task; shipped tasks: {shipped}, or the path of a .json file"
            bad("tasks", detail if "does not exist" in str(e) else str(e), name, index=i)
            continue
        layout = layouts[i] if i < len(layouts) else None
        if layout is None:
            continue
        try:
            validate_goal(task, layout.name, scene_objects(layout))
        except GoalError as e:
            fits = " ".join(str(e).splitlines()[1:]).strip()
            bad("tasks", f"does not fit scene {layout.name!r} (scenes[{i}]): {fits}", name, index=i)
    if problems:
        raise ConfigError(problems)
