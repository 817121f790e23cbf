"""Shared fixtures. Scenes are real ManiSkill scenes (CPU PhysX); building one takes
about 0.3 s, so tests that only read a scene share one per (scene, backend)."""
from __future__ import annotations

import pytest

from llftc_bench.envs.llftc_env import LLfTCEnv


@pytest.fixture(scope="session")
def env_cache():
    envs: dict[tuple, LLfTCEnv] = {}

    def get(scene: str, navigation: str = "physical", grasp: str = "magic", task: str | None = None) -> LLfTCEnv:
        key = (scene, navigation, grasp, task)
        if key not in envs:
            envs[key] = LLfTCEnv(scene, task, navigation=navigation, grasp=grasp, seed=0)
        return envs[key]

    yield get
    for env in envs.values():
        env.close()
