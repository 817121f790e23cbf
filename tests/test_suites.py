"""The benchmark suites (configs/suites/*.yaml, ``--suite NAME``): each loads and validates
on the real scene and task files, and each has the shape docs/suites.md documents."""
from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import pytest
import torch
import yaml

from llftc_bench.config import ConfigError, load_preset, parse_cli, validate
from llftc_bench.config.presets import suite_preset, suites
from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.llftc.features import feature_dim, features, needs_extras
from llftc_bench.resources import CONFIG_DIR
from llftc_bench.sim.goals import Status, goal_file, load_goal
from llftc_bench.sim.scene.layout import load_layout

REPO = Path(__file__).resolve().parents[1]
#: the shipped suites: their presets
SUITES = tuple(sorted(p.stem for p in (REPO / "configs" / "suites").glob("*.yaml")))


def test_the_shipped_suites():
    """Each suite is its preset (with its task orders) and a sweep file naming it, without orders of its own."""
    from llftc_bench.config.presets import preset_orders
    from llftc_bench.experiments.sweep import load_sweep

    assert tuple(suites()) == SUITES and len(SUITES) >= 6
    for name in SUITES:
        sweep = load_sweep(REPO / "baselines" / f"{name}.yaml")
        assert (sweep.suite, sweep.preset) == (name, REPO / "configs" / "suites" / f"{name}.yaml")
        assert [o.name for o in sweep.orders] == list(preset_orders(sweep.preset)) == ["default", "reversed"]
        assert "orders" not in yaml.safe_load((REPO / "baselines" / f"{name}.yaml").read_text())
        default = sweep.orders[0]
        cfg = load_preset(sweep.preset)
        assert (default.scenes, default.tasks) == (cfg.scenes, cfg.tasks)  # the default order is the preset's


@pytest.mark.parametrize("name", SUITES)
def test_each_suite_loads_and_validates(name):
    cfg = parse_cli(["--suite", name])
    validate(cfg)  # every scene file loads and every goal task fits its scene
    assert cfg.sources["scenes"].endswith(f"suites/{name}.yaml")
    assert cfg.eval.test_episodes >= 10 and cfg.eval.start == "lattice"
    if not name.startswith("paper"):  # learnable: pi_theta is trained from where it is tested
        assert cfg.protocol == "sequential" and cfg.env.train_start == "lattice"
        assert needs_extras(cfg.policy.features)


@pytest.fixture(scope="module")
def pi_success():
    """benchmarks/pi_success.py's ``pi_success`` (a script, not a package module), loaded once."""
    spec = importlib.util.spec_from_file_location("pi_success", REPO / "benchmarks" / "pi_success.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.pi_success


@pytest.mark.parametrize("name", [s for s in SUITES if s not in ("budget", "paper_learns")])  # their tasks: goals', paper's
def test_no_task_of_a_suite_is_dead(name, pi_success):
    # benchmarks/pi_success.py on the real scenes: pi completes each task in most of the
    # suite's first 10 training episodes (the trainer's seeds and starts) within the budget
    cfg = load_preset(suite_preset(name))
    rates = {(scene, task): rate for scene, task, rate, _, _ in pi_success(name, 10)}
    assert set(rates) == set(zip(cfg.scenes, cfg.tasks, strict=True))  # every task of the suite, once
    assert min(rates.values()) > 0.5, rates


def test_an_unknown_suite_lists_the_suites():
    with pytest.raises(ConfigError, match=r"--suite 'nope': no such suite; the suites are \['budget', 'goals', 'long', 'paper', 'paper_learns', 'rooms'\]"):
        parse_cli(["--suite", "nope"])
    with pytest.raises(ConfigError, match="give one of them"):
        parse_cli(["--suite", "rooms", "--config", "configs/smoke.yaml"])


def test_paper_is_the_paper_preset_but_for_pis_one_heuristic_and_three_apples():
    suite, paper = load_preset(suite_preset("paper")), load_preset("configs/paper.yaml")
    assert suite.policy.initial == "rrt_paper" and paper.policy.initial == "rrt"
    assert list(paper.scenes) == ["kitchen", "kitchen_island", "dining", "living", "studio"]
    assert list(suite.scenes) == [f"configs/scenes/variants/{s}_paper.yaml" if s in ("kitchen", "dining", "studio")
                                  else s for s in paper.scenes]
    same = dataclasses.replace(suite, policy=dataclasses.replace(suite.policy, initial="rrt"), scenes=paper.scenes,
                               eval=paper.eval, wandb=paper.wandb, checkpoint_every=paper.checkpoint_every, sources={})
    assert same.to_dict() == dataclasses.replace(paper, sources={}).to_dict()
    assert suite.policy.features == "paper" and feature_dim("paper") == 3


def test_paper_learns_is_paper_but_for_the_optimizer_steps_and_learning_rate():
    learns, paper = load_preset(suite_preset("paper_learns")), load_preset(suite_preset("paper"))
    assert (learns.buffer.capacity, learns.buffer.per_task, learns.buffer.selection) == (300, False, "b")
    assert (learns.policy.optimizer, learns.policy.steps, learns.policy.lr) != (paper.policy.optimizer,
                                                                              paper.policy.steps, paper.policy.lr)
    policy = dataclasses.replace(learns.policy, optimizer=paper.policy.optimizer, steps=paper.policy.steps,
                                 lr=paper.policy.lr)
    assert dataclasses.replace(learns, policy=policy, sources={}) == dataclasses.replace(paper, sources={})
    # the values are the tuning file's best mean pi_theta ACC, none of whose values reached its floor
    import json
    record = json.loads((REPO / "baselines" / "tuning" / "paper_learns-single-optimizer-steps-lr.json").read_text())
    best = max(record["values"], key=lambda v: v["acc_mean"])
    assert best["value"] == {"policy.optimizer": learns.policy.optimizer, "policy.steps": learns.policy.steps,
                             "policy.lr": learns.policy.lr}
    assert record["task_floor"] == 0.5 and record["chosen"] is None and record["seeds"] == [1000, 1001]
    assert all(min(v["task_acc"]) < 0.5 for v in record["values"])


def test_rooms_is_the_apple_in_five_rooms_seen_egocentrically():
    cfg = load_preset(suite_preset("rooms"))
    assert len(set(cfg.scenes)) == 5 and set(cfg.tasks) == {"pickup_apple"}
    assert cfg.policy.features == "egocentric"


def test_goals_is_one_household_with_five_kinds_of_goal():
    cfg = load_preset(suite_preset("goals"))
    assert len(set(cfg.scenes)) == 1 and len(set(cfg.tasks)) == len(cfg.tasks) >= 5
    statuses = {g.status for t in cfg.tasks for g in load_goal(goal_file(t)).subgoals}
    assert {Status.PickUp, Status.Open, Status.ToggleOn, Status.Put} <= statuses
    assert cfg.policy.features == "goal"


def test_budget_is_goals_under_the_papers_shared_300():
    budget, goals = load_preset(suite_preset("budget")), load_preset(suite_preset("goals"))
    assert (budget.buffer.capacity, budget.buffer.per_task, budget.buffer.selection) == (300, False, "b")
    assert (goals.buffer.capacity, goals.buffer.per_task) == (2000, True)
    assert dataclasses.replace(budget, buffer=goals.buffer, sources={}) == dataclasses.replace(goals, sources={})


def test_long_is_multi_step():
    cfg = load_preset(suite_preset("long"))
    assert len(cfg.tasks) >= 3 and all(len(load_goal(goal_file(t)).subgoals) >= 3 for t in cfg.tasks)
    assert cfg.policy.features == "goal"


def test_one_goal_network_input_for_every_goals_task():
    # the goals suite's tasks on its one scene, from one start: the same ranges and compass and a
    # goal code per first sub-goal (mug_to_counter begins as pickup_mug does: PickUp mug)
    cfg = load_preset(suite_preset("goals"))
    codes, poses = [], []
    for task in cfg.tasks:
        env = LLfTCEnv(cfg.scenes[0], task, navigation="teleport", observe=True)
        env.reset(seed=5, start="lattice")
        f = features(env.state, "goal")
        assert f.shape == (feature_dim("goal"),)
        codes.append(tuple(f[14:34].tolist()))
        poses.append(f[:10])
        env.close()
    assert cfg.tasks[1] == "pickup_mug" and cfg.tasks[4] == "mug_to_counter" and codes[1] == codes[4]
    assert len(set(codes)) == 4 and all(torch.allclose(p, poses[0], atol=1e-6) for p in poses)


def test_single_task_pi_theta_on_a_goals_task_reaches_the_gate_on_a_short_budget(tmp_path):
    """The learnability gate (single-task pi_theta success >= 0.8) on the real kitchen_fridge:
    `single` trained on PickUp mug alone for 8 training episodes (the suite's 40 cut to 8),
    then 10 test episodes from lattice starts. Validation seed 1000 (seeds 1001 and 1002 gave
    0.9 and 1.0 at this budget). Before training (row 0) the fresh network completes none."""
    from llftc_bench.cli import run
    cfg = parse_cli(["--suite", "goals", "--method", "single", "--seed", "1000", "--wandb", "disabled",
                     "--scenes", "configs/scenes/variants/kitchen_fridge.yaml", "--tasks", "pickup_mug",
                     "--epochs", "8"])
    parts = run.build(cfg, tmp_path / "run")
    try:
        parts.trainer.run()
    finally:
        for env in parts.envs:
            env.close()
    success = parts.checkpoints.results(parts.trainer).to_json()["policies"]["pi_theta"]["success"]
    assert success[0] == [0.0] and success[1][0] >= 0.8, success


_FRIDGE_HOLDS = [str(p.relative_to(CONFIG_DIR.parent)) for p in sorted(CONFIG_DIR.glob("scenes/**/*.yaml"))
                 if any(o.support == "fridge" for o in load_layout(p).objects.values())]


@pytest.mark.parametrize("scene", _FRIDGE_HOLDS)
def test_an_open_fridge_door_clears_the_walls_where_the_fridge_holds_an_object(scene):
    """The open door of a fridge with an object inside stays inside the room, on the real scene
    (the door's collision box, 4 cm thick, at OpenObject's angle). kitchen_fridge_apple's fridge
    stood where kitchen_fridge's does, hinge on the east wall: the open door lay 2 cm in the wall,
    and PhysX pushed the apple off the shelf in some runs (long suite: pi completed the task in
    7 of 40 training episodes, finetune, validation seed 1000)."""
    import numpy as np
    import sapien

    from llftc_bench.sim.scene.assets import DOOR_OPEN_ANGLE, FRIDGE_W
    assert {"configs/scenes/dining.yaml", "configs/scenes/variants/kitchen_fridge_apple.yaml"} <= set(_FRIDGE_HOLDS)
    env = LLfTCEnv(scene, "pickup_apple", navigation="teleport")
    try:
        env.reset(seed=0)
        env.sim_env.set_door_angle(DOOR_OPEN_ANGLE)
        door = env.sim_env._door_link_px.entity_pose
        corners = np.array([np.asarray((door * sapien.Pose([dx, dy, 0])).p)[:2]
                            for dx in (-0.02, 0.02) for dy in (-FRIDGE_W, 0.0)])
        x0, y0, x1, y1 = env.room_bounds
        assert (corners[:, 0] > x0).all() and (corners[:, 0] < x1).all(), corners
        assert (corners[:, 1] > y0).all() and (corners[:, 1] < y1).all(), corners
    finally:
        env.close()
