"""Every object of a run, from its validated config: the one place a whole Config is read.

:func:`build` makes the environments (one per distinct scene and task), the initial
policy, the method (a learning rule from :data:`llftc_bench.methods.METHODS`, built from
the policy section's optimizer settings and its own config section, see
:func:`llftc_bench.config.method_arguments`; none for a baseline without a learning rule,
:mod:`llftc_bench.protocol.plan`), the shared buffer, the trainer and its checkpoints.
"""
from __future__ import annotations

import dataclasses
import functools
import platform
import random
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from llftc_bench import pins
from llftc_bench.config import Config, config_hash, method_arguments
from llftc_bench.resources import SOURCE_ROOT

REPO = SOURCE_ROOT  # the clone llftc_bench runs from; None when installed from a wheel (commit "unknown")


#: paths whose changes do not make a checkout ``-dirty``: result data, not code (a sweep in a
#: clean clone writes its runs and leaderboard there; a run in a clone that holds another
#: sweep's result files runs the commit's code all the same)
NOT_CODE = ("leaderboards",)


def git_commit() -> str:
    """HEAD of the clone, with ``-dirty`` when a tracked file other than :data:`NOT_CODE` differs from it."""
    if REPO is None:  # not a clone: the git repository around site-packages (if any) is not this code's
        return "unknown"
    try:
        out = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no", "--", ".",
                                *(f":(exclude){p}" for p in NOT_CODE)],
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "") if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("llftc_bench", "torch", "torchrl", "tensordict", "mani_skill", "sapien", "numpy", "quadprog"):
        try:
            out[pkg] = version(pkg.replace("_", "-") if pkg == "mani_skill" else pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def recorded_config(cfg: Config) -> dict:
    """The config a result file records: without ``resume`` and ``overwrite``, which say
    how this process started, not what the run is (a resumed run records what a fresh one does)."""
    return dataclasses.replace(cfg, resume=None, overwrite=False).to_dict()


def method_kwargs(cfg: Config) -> dict[str, Any]:
    """The keyword arguments of ``cfg.method``'s constructor: the optimizer settings of the
    ``policy`` section (with the divergence bound), the seed, and the fields of the method's own config section."""
    from llftc_bench.methods import load_method

    p = cfg.policy
    section = load_method(cfg.method).config_section
    hyper = method_arguments(getattr(cfg, section)) if section else {}
    return dict(lr=p.lr, steps=p.steps, batch_size=p.batch_size, seed=cfg.seed, optimizer=p.optimizer,
                max_loss=p.max_loss, **hyper)


def _wrapped(wrap_env: Callable, factory: Callable):
    return wrap_env(factory())


@dataclass
class RunParts:
    """What :func:`build` makes: the trainer, its checkpoints, the results' fixed part and
    the environments (close them when done)."""

    trainer: Any  # llftc_bench.protocol.trainer.Trainer
    checkpoints: Any  # llftc_bench.outputs.checkpoint.Checkpoints
    meta: Any  # llftc_bench.protocol.results.RunMeta
    envs: list


def build(cfg: Config, run_dir: Path, on_episode: Callable | None = None,
          wrap_env: Callable | None = None) -> RunParts:
    """Every object of a run, from its config.

    ``wrap_env`` (optional) wraps each task's :class:`~llftc_bench.env.llftc_env.LLfTCEnv`
    into another TorchRL env, e.g. ``lambda env: TransformedEnv(env, StepCounter())``: the
    trainer gets env factories and uses only the EnvBase API plus the LLfTCEnv extras it
    reaches with :func:`~llftc_bench.env.llftc_env.base_of`.
    """
    import numpy as np
    import torch

    from llftc_bench.env.llftc_env import LLfTCEnv
    from llftc_bench.llftc.buffer import SharedBuffer
    from llftc_bench.llftc.features import feature_dim, needs_extras
    from llftc_bench.llftc.policy_net import PolicyNet
    from llftc_bench.llftc.registry import INITIAL_POLICIES
    from llftc_bench.methods import make_method
    from llftc_bench.outputs.checkpoint import Checkpoints
    from llftc_bench.outputs.video import TestVideos
    from llftc_bench.protocol.plan import plan_for
    from llftc_bench.protocol.results import RunMeta
    from llftc_bench.protocol.schedule import build_schedule
    from llftc_bench.protocol.trainer import TaskSlot, Trainer, TrainerHooks, TrainerOptions
    from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS

    # one seed for everything (each episode also reseeds its scene and its own generators)
    random.seed(cfg.seed)
    np.random.seed(cfg.seed)
    torch.manual_seed(cfg.seed)
    pins.enforce()  # one thread per pool (sweeps run processes in parallel), also where torch loaded first
    e = cfg.env
    factories: dict[tuple[str, str], Callable] = {}  # one env factory per distinct scene and task
    slots = []
    for scene, task in zip(cfg.scenes, cfg.tasks, strict=True):
        if (scene, task) not in factories:
            factory = functools.partial(
                LLfTCEnv, scene, task, navigation=e.navigation, grasp=e.grasp, max_actions=e.max_actions,
                seed=cfg.seed, move_step=e.move_step, rotate_degrees=e.rotate_degrees, look_degrees=e.look_degrees,
                visibility_distance=e.visibility_distance, interaction_distance=e.interaction_distance,
                render=cfg.video, observe=needs_extras(cfg.policy.features))
            factories[(scene, task)] = factory if wrap_env is None else functools.partial(_wrapped, wrap_env, factory)
        slots.append(TaskSlot(Path(scene).stem, task, factories[(scene, task)]))
    dim = feature_dim(cfg.policy.features)
    plan = plan_for(cfg.method)
    method = None
    if plan.learns:
        method = make_method(cfg.method, PolicyNet(dim, hidden=cfg.policy.hidden), **method_kwargs(cfg))
    buffer = SharedBuffer(cfg.buffer.capacity, dim, headroom=e.max_actions, per_task=cfg.buffer.per_task,
                          num_tasks=len(cfg.scenes), selection=cfg.buffer.selection, seed=cfg.seed,
                          logits_dim=NUM_ACTIONS if method is not None and method.stores_logits else None)
    meta = RunMeta(run=run_dir.name, method=cfg.method, protocol=cfg.protocol, seed=cfg.seed,
                   task_order=[s.scene for s in slots], tasks=list(cfg.tasks), config=recorded_config(cfg),
                   config_hash=config_hash(cfg), git_commit=git_commit(), versions=versions(),
                   platform=pins.record())
    ev = cfg.eval
    schedule = build_schedule(len(slots), cfg.protocol, cfg.epochs, plan, ev.test_episodes, ev.every_cycle,
                              ev.pass_rows, ev.side_rows)
    options = TrainerOptions(feature_set=cfg.policy.features, protocol=cfg.protocol, epochs=cfg.epochs,
                             test_episodes=ev.test_episodes, max_actions=e.max_actions, seed=cfg.seed,
                             test_seed_offset=ev.seed_offset, test_start=ev.start, train_start=e.train_start,
                             cut_loops=ev.cut_loops, escape_loops=ev.escape_loops, test_max_actions=ev.max_actions,
                             checkpoint_every=cfg.checkpoint_every)
    test_hook = None
    if cfg.video:
        filmed = ("llftc",) if "llftc" in plan.policies else (plan.main,)  # the combined test: 2 rows, not every row
        test_hook = TestVideos(slots, run_dir / "videos", filmed, ev.test_episodes)
    checkpoints = Checkpoints(run_dir, meta)
    trainer = Trainer(slots=slots, method=method, plan=plan, buffer=buffer, make_pi=INITIAL_POLICIES[cfg.policy.initial],
                      schedule=schedule, options=options,
                      hooks=TrainerHooks(on_episode=on_episode, on_checkpoint=checkpoints.save, test_hook=test_hook))
    return RunParts(trainer, checkpoints, meta, trainer.envs)
