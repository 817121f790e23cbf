"""The shared sections of a run config: one frozen dataclass each, and a method section's arguments.

The shared sections are fixed fields of :class:`~llftc_bench.config.schema.Config`: ``env``,
``policy``, ``buffer``, ``eval``. A method's section (its hyperparameters) is declared by the
method itself, the dataclass its class names as ``config`` (:mod:`llftc_bench.methods.hyperparameters`;
the schema reads it, :func:`~llftc_bench.config.schema.method_sections`), and
:func:`method_arguments` turns a section into the method constructor's keyword arguments: each
field by its attribute name, or by its ``arg`` (see :func:`~llftc_bench.config.fields.setting`).
Files and ``--help`` list method sections between ``buffer`` and ``eval``.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from llftc_bench.config.fields import setting

#: wandb modes (``disabled`` logs CSV only)
WANDB_MODES = ("offline", "online", "disabled")
#: pi_theta optimizers; must match what ``llftc_bench.methods.base.Method`` accepts
OPTIMIZERS = ("sgd", "adam")
#: the shipped scenes in the benchmark's task order (kitchen first, as in the paper's Table 2)
PAPER_SCENES = ("kitchen", "kitchen_island", "dining", "living", "studio")


@dataclass(frozen=True)
class EnvConfig:
    """The discrete action layer and perception of ``LLfTCEnv`` (``llftc_bench.env.llftc_env``)."""

    navigation: str = setting("teleport", "base motion: teleport (collision-checked poses, ~10x faster) or physical; both PhysX")
    grasp: str = setting("magic", "grasp: magic (a drive holds the object) or physical (IK + friction)")
    max_actions: int = setting(200, "discrete actions per episode before it counts as failed (paper: 200)")
    move_step: float = setting(0.25, "MoveAhead/MoveBack distance in metres (AI2-THOR: 0.25)")
    rotate_degrees: float = setting(90.0, "RotateLeft/RotateRight angle in degrees")
    look_degrees: float = setting(30.0, "LookUp/LookDown head tilt step in degrees")
    visibility_distance: float = setting(1.5, "metres within which an object can be visible (AI2-THOR: 1.5)")
    interaction_distance: float = setting(1.0, "metres from the shoulder within which an object is reachable (arm reach)")
    train_start: str = setting("jitter", "training episodes' start: jitter (the layout's start +- its jitter, the paper) or lattice (anywhere on the reachable lattice, as tests start; other seeds)")


@dataclass(frozen=True)
class PolicyConfig:
    """The initial policy pi and the learned policy pi_theta (an MLP) with its optimizer."""

    initial: str = setting("rrt", "initial policy pi: rrt (the paper's text, with a goal seek), rrt_paper (the paper's one heuristic only), rrt_focused (the suites': few random interactions, no head tilts) or random (the paper's code)")
    features: str = setting("default", "pi_theta's input features: default (x, y, z, heading) or paper (x, y, z), ...")
    hidden: tuple[int, ...] = setting((100, 100), "hidden layer widths of pi_theta (paper: 100, 100)")
    lr: float = setting(0.001, "learning rate (paper: 0.001)")
    optimizer: str = setting("adam", "optimizer: adam or sgd (the paper's GEM reference)")
    steps: int = setting(20, "gradient steps per update (one update per training episode)")
    batch_size: int | None = setting(None, "entries per gradient step; none = all train entries (the paper)")
    max_loss: float = setting(1e6, "a training step whose loss is above this (or NaN/inf) stops the run as diverged, exit status 3 (finished committed runs: at most 5.3)", hash_default=False)


@dataclass(frozen=True)
class BufferConfig:
    """The one shared replay buffer of (s, a, B) entries."""

    capacity: int | None = setting(300, "entries kept after each episode across all tasks, the memory budget (paper: 300); null: unbounded, every pair kept (always joint's)")
    per_task: bool = setting(False, "keep capacity entries of each task instead of across all tasks (a later task is not starved by the first ones' pairs)")
    selection: str = setting("b", "which entries the buffer keeps: b (lowest B over all tasks, the paper), b_balanced (lowest B within equal per-task quotas), reservoir (a uniform sample of every pair offered) or ring (each task's most recent, equal quotas)", hash_default=False)


@dataclass(frozen=True)
class EvalConfig:
    """When and how often the test episodes run (they fill the R and A matrices)."""

    test_episodes: int = setting(1, "test episodes per cell (row, task, policy); 12 gives a per-cell Wilson interval no wider than +-0.25")
    seed_offset: int = setting(100000, "test episode seeds are seed + seed_offset + i, apart from training seeds")
    every_cycle: bool = setting(False, "test after every task of every epoch; off = after each task of the first pass + the end")
    pass_rows: bool = setting(True, "cyclic: test after each pass and after every task of the last pass (the summary metrics' pass)")
    side_rows: str = setting("ends", "where the LLfTC combined test (and pi alone) run: ends (row 0 and the last row), every (every row) or none (pi_theta alone)")
    max_actions: int | None = setting(None, "test episodes' action budget (a failure counts this many actions); null: env.max_actions, the training budget")
    cut_loops: bool = setting(True, "end a pi_theta test episode as a failure at the budget when its state repeats (a greedy cycle; same success and actions, less time)")
    escape_loops: bool = setting(False, "with cut_loops: at a repeated state pi_theta takes its best verb not yet taken from it in this episode (a tabu memory), cut only when every verb was")
    start: str = setting("lattice", "test episodes' start: lattice (anywhere on the reachable lattice, objects varied) or jitter (the training start)")


def method_arguments(section: Any) -> dict[str, Any]:
    """A method section as the method constructor's keyword arguments."""
    return {f.metadata.get("arg") or f.name: getattr(section, f.name) for f in dataclasses.fields(section)}
