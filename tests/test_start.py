"""Test episodes' start poses and object places (llftc_bench.env.start), on the real scenes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.env.navgrid import NavGrid
from llftc_bench.env.start import lattice_start, reachable_cells
from llftc_bench.sim.scene.ids import SCENE_IDS
from llftc_bench.sim.scene.layout import load_layout

SCENES = tuple(SCENE_IDS)


def layout_lattice(env: LLfTCEnv) -> NavGrid:
    """The lattice of the layout's own start pose (what every episode's moves walk on)."""
    lay = env.layout
    return NavGrid(lay, (*lay.robot_position, lay.robot_yaw), env.executor.move_step)


@pytest.mark.parametrize("scene", SCENES)
def test_lattice_starts_differ_are_on_the_lattice_and_free(env_cache, scene):
    env = env_cache(scene, "teleport")
    grid = layout_lattice(env)
    reach = set(reachable_cells(grid))
    poses = []
    for seed in (11, 12):
        env.reset(seed=seed, start="lattice")
        x, y, yaw = env.robot_pose
        cell = grid.cell_of(x, y)
        assert np.allclose(grid.world(cell), (x, y), atol=0.01), (scene, seed, (x, y))  # on a lattice point
        assert cell in reach and grid.is_free(x, y)  # free and connected to the layout's start
        k = (yaw - env.layout.robot_yaw) / (math.pi / 2)
        assert abs(k - round(k)) < 0.01  # one of the lattice's four headings
        for name, place in env.layout.objects.items():  # every pickable rests on its support
            assert env.sim_env.on_receptacle(name, place.support), (scene, seed, name)
        poses.append((x, y, yaw))
    assert poses[0] != poses[1]


def test_same_seed_same_start_in_two_envs_and_training_start_unchanged():
    a, b = LLfTCEnv("kitchen", navigation="teleport"), LLfTCEnv("kitchen", navigation="teleport")
    try:
        a.reset(seed=5, start="lattice")
        b.reset(seed=5, start="lattice")
        assert np.allclose(a.robot_pose, b.robot_pose, atol=1e-4)
        pa, pb = (e.sim_env.reference_point("apple") for e in (a, b))
        assert np.allclose(pa, pb, atol=1e-4)
        assert np.allclose(a.robot_pose[:2], lattice_start(a.layout, 0.25, 5)[:2], atol=0.01)
        a.reset(seed=5)  # training: the layout's start +- its jitter (0.05 m)
        lay = a.layout
        assert np.all(np.abs(np.array(a.robot_pose[:2]) - lay.robot_position) <= lay.jitter_position + 1e-3)
    finally:
        a.close()
        b.close()


def test_lattice_objects_vary_within_the_test_spread(env_cache):
    env = env_cache("kitchen", "teleport")
    lay = load_layout("kitchen")
    assert lay.test_spread == 0.15  # configs/scenes/kitchen.yaml: jitter.test_objects
    offsets = []
    for seed in range(6):
        env.reset(seed=seed, start="lattice")
        p = env.sim_env.reference_point("apple")[:2]
        c, half, _ = env.sim_env.support_frame("counter")
        local = p - c  # the counter's yaw is 0
        assert np.all(np.abs(local - lay.objects["apple"].offset) <= 0.15 + 1e-3)
        assert np.all(np.abs(local) <= half - 0.08 + 1e-3)  # inside the top, a margin from its edge
        offsets.append(local)
    spread = np.ptp(np.array(offsets), axis=0)
    assert spread.max() > 0.1  # more than the training jitter of +- 0.05 m can give


def test_unknown_start_mode_is_named(env_cache):
    with pytest.raises(ValueError, match="start='grid'"):
        env_cache("kitchen", "teleport").reset(seed=0, start="grid")


def test_the_reachable_starts_are_computed_once_per_layout_and_equal_a_fresh_grid(env_cache):
    from llftc_bench.env.navgrid import NavGrid
    from llftc_bench.env.start import reachable_starts

    layout = env_cache("kitchen").layout
    grid = NavGrid(layout, (*layout.robot_position, layout.robot_yaw), 0.25)
    fresh = [grid.world(c) for c in reachable_cells(grid)]
    first = reachable_starts(layout, 0.25)
    assert first == fresh and reachable_starts(layout, 0.25) is first   # the second call is the cached list
    assert reachable_starts(layout, 0.5) is not first                    # another move step: another lattice
