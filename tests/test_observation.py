"""Observation extras and the egocentric / goal feature sets on the real scenes, robot placed by hand.

Every expected number is worked out by hand from configs/scenes/kitchen.yaml: room 5 x 4 m
(walls at x = +-2.5, y = +-2), the table's footprint x in [-0.15, 0.75], y in [-0.75, -0.05],
the counter's x in [-1.2, 1.2], y in [1.35, 1.95]. The robot is placed at an exact pose
(``start_pose``); rays start at the base centre.
"""
from __future__ import annotations

import math

import pytest
import torch

from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.env.observation import GOAL_DIM, GOAL_KINDS, MAX_RANGE, goal_code, kinds, ray_ranges
from llftc_bench.llftc.features import feature_dim, features, needs_extras
from llftc_bench.sim.actions.vocabulary import Action
from llftc_bench.sim.goals import goal_file, load_goal
from llftc_bench.sim.scene.layout import footprints, load_layout


def place(env: LLfTCEnv, x: float, y: float, yaw: float) -> None:
    """Put the robot at (x, y, yaw) exactly, objects at their layout places, and read the state."""
    env.gym_env.reset(seed=0, options={"start_pose": (x, y, yaw), "object_spread": 0.0})
    env.executor.reset()
    env.subgoal_index = 0
    env._perceive(None)


@pytest.fixture(scope="module")
def kitchen():
    env = LLfTCEnv("kitchen", "mug_to_counter", navigation="teleport", observe=True)
    yield env
    env.close()


def test_ranges_facing_the_west_wall(kitchen):
    place(kitchen, -1.5, -1.2, math.pi)
    r = kitchen.state["ranges"]
    assert math.isclose(float(kitchen.state["heading"][0]), math.pi, abs_tol=1e-3) or \
        math.isclose(float(kitchen.state["heading"][0]), -math.pi, abs_tol=1e-3)
    # ray k at heading pi + k * 45 degrees: ahead the west wall 1.0 m; 45 deg left (south-west)
    # the south wall at 0.8 / sin 45; left (south) 0.8 m; behind (east) 4.0 m capped; right (north) 3.2 capped
    assert r[0] == pytest.approx(1.0, abs=2e-3)
    assert r[1] == pytest.approx(0.8 * math.sqrt(2), abs=3e-3)
    assert r[2] == pytest.approx(0.8, abs=2e-3)
    assert r[4] == pytest.approx(MAX_RANGE) and r[6] == pytest.approx(MAX_RANGE)
    assert r[7] == pytest.approx(1.0 * math.sqrt(2), abs=3e-3)  # north-west: the west wall first


def test_ranges_facing_the_table(kitchen):
    place(kitchen, -1.0, -0.4, 0.0)
    r = kitchen.state["ranges"]
    assert r[0] == pytest.approx(0.85, abs=2e-3)  # the table's west face at x = -0.15
    assert r[4] == pytest.approx(1.5, abs=2e-3)  # behind: the west wall
    assert r[6] == pytest.approx(1.6, abs=2e-3)  # right (south): y = -2


def test_ray_ranges_hits_a_rotated_box_by_hand():
    # a 1 x 1 box turned 45 degrees at (2, 0): its nearest corner on the x axis is at 2 - sqrt(0.5)
    box = [(torch.tensor([2.0, 0.0]).numpy(), torch.tensor([0.5, 0.5]).numpy(), math.pi / 4)]
    r = ray_ranges(box, (-5.0, -5.0, 5.0, 5.0), 0.0, 0.0, 0.0, num_rays=4, max_range=10.0)
    assert r[0] == pytest.approx(2 - math.sqrt(0.5), abs=1e-6)
    assert list(r[1:]) == pytest.approx([5.0, 5.0, 5.0])


def test_target_in_the_robot_frame_and_its_memory(kitchen):
    # the mug stands on the table at offset (-0.1, 0.1): (0.2, -0.3); the robot 1.0 m west of it facing east
    place(kitchen, -0.8, -0.3, 0.0)
    s = kitchen.state
    mug = kitchen.object_names.index("mug")
    assert int(s["target"][0]) == mug and bool(s["visible"][mug])
    mx, my = (float(v) for v in kitchen.sim_env.reference_point("mug")[:2])
    assert (mx, my) == pytest.approx((0.2, -0.3), abs=1e-3)
    f, g = features(s, "egocentric_seen"), features(s, "egocentric")
    assert feature_dim("egocentric_seen") == 15 == f.shape[-1] and feature_dim("egocentric") == 14 == g.shape[-1]
    assert f[8:10].tolist() == pytest.approx([1.0, 0.0], abs=1e-5)  # compass: east
    assert f[10:12].tolist() == pytest.approx([1.0, 0.0], abs=2e-3)  # 1 m ahead, on the centre line
    assert f[12].item() == 1.0  # seen
    assert g[10:12].tolist() == pytest.approx([1.0, 0.0], abs=2e-3)
    # turn left: the mug is now on the robot's right (left = -1 m) and out of view, yet remembered
    kitchen.step_action(Action.RotateLeft)
    s = kitchen.state
    assert not bool(s["visible"][mug]) and bool(s["seen"][mug])
    f, g = features(s, "egocentric_seen"), features(s, "egocentric")
    assert f[8:10].tolist() == pytest.approx([0.0, 1.0], abs=2e-3)  # compass: north
    assert f[10:12].tolist() == pytest.approx([0.0, -1.0], abs=5e-3)
    assert f[12].item() == 1.0 and f[13].item() == 0.0 and f[14].item() == 0.0  # seen, not reachable, not held
    assert g[10:12].tolist() == pytest.approx([0.0, -1.0], abs=5e-3) and g[12:].tolist() == [0.0, 0.0]


def test_the_unseen_target_is_zero_in_egocentric_seen_and_known_in_egocentric(kitchen):
    # facing west at (-0.8, -0.3) the mug (0.2, -0.3) is 1 m behind the robot: never seen
    place(kitchen, -0.8, -0.3, math.pi)
    s = kitchen.state
    mug = kitchen.object_names.index("mug")
    assert not bool(s["seen"][mug])
    assert features(s, "egocentric_seen")[10:13].tolist() == [0.0, 0.0, 0.0]
    assert features(s, "egocentric")[10:12].tolist() == pytest.approx([-1.0, 0.0], abs=2e-3)


def test_reset_forgets_and_restore_brings_back_the_memory(kitchen):
    place(kitchen, -0.8, -0.3, 0.0)
    snap = kitchen.snapshot()
    kitchen.step_action(Action.RotateLeft)
    kitchen.reset(seed=3)
    mug = kitchen.object_names.index("mug")
    assert bool(kitchen.state["seen"][mug]) == bool(kitchen.state["visible"][mug])
    kitchen.restore(snap)
    kitchen.step_action(Action.RotateLeft)
    assert bool(kitchen.state["seen"][mug]) and not bool(kitchen.state["visible"][mug])


def test_goal_code_follows_the_active_subgoal(kitchen):
    # mug_to_counter: PickUp(mug), then Put(mug -> counter). Code: 6 statuses, 7 kinds, 7 kinds
    assert GOAL_KINDS == ("apple", "mug", "fridge", "light_switch", "table", "counter", "sofa") and GOAL_DIM == 20
    place(kitchen, -0.55, -0.3, 0.0)  # 0.75 m west of the mug, facing it (a free lattice-like point)
    code = kitchen.state["goal"]
    assert code.nonzero().flatten().tolist() == [0, 6 + 1]  # PickUp, mug
    mug = kitchen.object_names.index("mug")
    assert bool(kitchen.state["reachable"][mug])
    pose = features(kitchen.state, "goal")[:10]
    kitchen.step_action(Action.PickupObject, mug)
    assert kitchen.subgoal_index == 1
    code = kitchen.state["goal"]
    assert code.nonzero().flatten().tolist() == [1, 6 + 1, 13 + 5]  # Put, mug, onto a counter
    assert int(kitchen.state["target"][0]) == kitchen.object_names.index("counter")
    f = features(kitchen.state, "goal")
    assert feature_dim("goal") == 34 == f.shape[-1]
    assert torch.allclose(f[:10], pose, atol=1e-6)  # the same ranges and compass (the base did not move) ...
    assert f[14:34].tolist() == code.tolist() and f[13].item() == 1.0  # ... another goal; holding
    # the counter's top centre (0, 1.65, 0.9) in the robot frame (facing east at (-0.55, -0.3))
    c = kitchen.state["object_pos"][kitchen.object_names.index("counter")]
    assert c.tolist() == pytest.approx([0.0, 1.65, 0.9], abs=1e-5)
    assert f[10:12].tolist() == pytest.approx([0.55, 1.95], abs=1e-3)


def test_goal_code_by_hand_and_kinds():
    layout = load_layout("dining")
    k = kinds(layout)
    assert k["dining_table"] == "table" and k["sideboard"] == "counter" and k["fridge"] == "fridge"
    g = load_goal(goal_file("fridge_apple_to_table")).subgoals
    assert goal_code(g[0], k).nonzero()[0].tolist() == [2, 6 + 2]  # Open, fridge
    assert goal_code(g[2], k).nonzero()[0].tolist() == [1, 6 + 0, 13 + 4]  # Put, apple, table
    assert len(footprints(layout)) == 3


def test_pose_sets_read_no_extras():
    assert not any(needs_extras(n) for n in ("paper", "default", "gaze"))
    assert needs_extras("egocentric") and needs_extras("egocentric_seen") and needs_extras("goal")
