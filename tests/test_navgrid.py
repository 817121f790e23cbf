"""The reachable-positions lattice: free test against the layout, paths around furniture."""
from __future__ import annotations

import math

import numpy as np

from llftc_bench.env.navgrid import ROBOT_RADIUS, NavGrid
from llftc_bench.sim.scene.layout import load_layout, parse_layout

ROOM = {"name": "box", "room": [4.0, 4.0],
        "furniture": [{"name": "block", "kind": "counter", "center": [0.0, 0.0], "half_size": [0.2, 1.2], "height": 0.9}],
        "fridge": {"center": [-1.65, 1.6], "yaw": 0}, "light_switch": {"position": [2.0, 0.0], "yaw": 180},
        "objects": {"apple": {"support": "block"}}, "robot": {"position": [-1.0, 0.0], "yaw": 0}}


def test_free_points_respect_walls_and_furniture():
    g = NavGrid(load_layout("kitchen"), (-1.6, -1.2, 0.0), 0.25)
    assert g.is_free(-1.6, -1.2)  # the start
    assert not g.is_free(0.3, -0.4)  # the table's centre
    assert not g.is_free(0.3, -0.4 + 0.35 + ROBOT_RADIUS - 0.01)  # just inside the inflated edge
    assert g.is_free(0.3, -0.4 - 0.35 - ROBOT_RADIUS - 0.01)  # just outside it
    assert not g.is_free(-2.5 + ROBOT_RADIUS - 0.01, 0.0)  # against the west wall


def test_lattice_follows_the_start_heading():
    yaw = math.radians(30)
    g = NavGrid(load_layout("kitchen"), (-1.6, -1.2, yaw), 0.25)
    x, y = g.world((1, 0))
    assert np.allclose([x, y], [-1.6 + 0.25 * math.cos(yaw), -1.2 + 0.25 * math.sin(yaw)])
    assert g.cell_of(x, y) == (1, 0) and g.cell_of(*g.world((-3, 2))) == (-3, 2)


def test_path_goes_round_an_obstacle_and_avoids_blocked_edges():
    g = NavGrid(parse_layout(ROOM, "box"), (-1.0, 0.0, 0.0), 0.5)
    # start (-1, 0); goal (1, 0) behind a wall x in [-0.2, 0.2], y in [-1.2, 1.2] (inflated by 0.33):
    # free rows must have |y| > 1.53, i.e. y = +-1.5 is not free but the room ends at 2 - 0.33 = 1.67,
    # so no lattice row (spacing 0.5: y = 0, 0.5, 1.0, 1.5) passes: unreachable
    assert g.path((0, 0), (4, 0)) is None
    g2 = NavGrid(parse_layout(ROOM, "box"), (-1.0, 0.0, 0.0), 0.25)
    # spacing 0.25: row y = 1.5 < 1.53 is inside the inflated wall, y = 1.75 > 1.67 is outside
    # the room: still unreachable
    assert g2.path((0, 0), (8, 0)) is None
    room = dict(ROOM, furniture=[dict(ROOM["furniture"][0], half_size=[0.2, 0.8])])
    g3 = NavGrid(parse_layout(room, "box"), (-1.0, 0.0, 0.0), 0.25)
    # wall now |y| <= 0.8 (+0.33 = 1.13): rows y = 1.25 and 1.5 pass. Shortest: up 5 (to y = 1.25),
    # right 8 (x -1 -> 1), down 5 = 18 moves
    path = g3.path((0, 0), (8, 0))
    assert path is not None and len(path) == 18
    assert all(c in g3.free for c in path)
    for nxt in ((0, 1), (0, -1), (1, 0)):  # only the step back is left: one back, one more forward
        g3.block((0, 0), nxt)
    detour = g3.path((0, 0), (8, 0))
    assert detour is not None and len(detour) == 20 and detour[0] == (-1, 0)


def _state(x: float, y: float, heading: float, visible=(), reachable=(), names=("apple", "fridge", "light_switch", "block")):
    import torch
    from tensordict import TensorDict

    n = len(names)
    mask = lambda idx: torch.tensor([i in idx for i in range(n)])  # noqa: E731
    pos = torch.zeros(n, 3)
    pos[0] = torch.tensor([0.0, 0.0, 0.95])  # the apple on the block
    return TensorDict({"agent_pos": torch.tensor([x, y, 1.4]), "heading": torch.tensor([heading]),
                       "head_tilt": torch.tensor([0.56]), "visible": mask(visible), "reachable": mask(reachable),
                       "object_pos": pos, "held": mask(()), "is_open": mask(()), "is_on": mask(())}, [])


def test_rrt_on_the_grid_turns_towards_its_path_and_seeks_a_seen_goal():
    from llftc_bench.llftc.initial_policy import RRTPolicy
    from llftc_bench.sim.actions.vocabulary import Action
    from llftc_bench.sim.goals import parse_goal

    layout = parse_layout(ROOM, "box")
    goal = parse_goal({"object": "apple", "status": "PickUp"}).subgoals[0]
    names = ("apple", "fridge", "light_switch", "block")
    grid = NavGrid(layout, (-1.0, 0.0, 0.0), 0.25)
    pi = RRTPolicy(p_interact=0.0, p_look=0.0)
    s = _state(-1.0, 0.0, 0.0, visible=(0,))  # the apple is seen (1 m ahead, behind the block's face)
    pi.reset(s, layout.bounds, grid=grid)
    verb, _ = pi.act(s, goal, names, True, np.random.default_rng(0))
    # the block's inflated face is at x = -0.2 - 0.33 = -0.53, so (-0.5, 0) is not free and the free
    # lattice point nearest the apple is (-0.75, 0): one cell straight ahead, so MoveAhead
    assert verb is Action.MoveAhead and pi._seek_cell == (1, 0)
    s2 = _state(-1.0, 0.0, math.pi, visible=())  # facing away: it still remembers the apple
    verb2, _ = pi.act(s2, goal, names, True, np.random.default_rng(0))
    assert verb2 in (Action.RotateLeft, Action.RotateRight)
    s3 = _state(-1.0, 0.0, 0.0, visible=(0,), reachable=(0,))
    assert pi.act(s3, goal, names, True, np.random.default_rng(0)) == (Action.PickupObject, 0)
