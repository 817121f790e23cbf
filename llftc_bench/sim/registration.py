"""The gymnasium ids of the household scenes, registered by ``import llftc_bench`` without
importing ManiSkill, SAPIEN or torch (a few milliseconds, against ~3 s for
:mod:`llftc_bench.sim.household`).

ManiSkill registers an env with ``mani_skill.utils.registration.register_env``: an entry in
its own ``REGISTERED_ENVS`` (used by ``mani_skill.utils.registration.make``) and a
``gymnasium.register`` whose entry point is ``partial(make, env_id=uid)``, with
``disable_env_checker=True`` and ManiSkill's ``TimeLimitWrapper`` as an additional wrapper.
:func:`register` puts a placeholder with the same settings into gymnasium's registry whose
entry point first imports :mod:`llftc_bench.sim.household`, then calls ManiSkill's
``make``, so ``gymnasium.make("LLfTC-Kitchen-v0", ...)`` after ``import llftc_bench`` builds
the same env, wrapped the same way, as after ``import llftc_bench.sim.household``.
Importing ``household`` calls :func:`release` before its own ``register_env`` calls, so
ManiSkill's registrations replace the placeholders without gymnasium's "Overriding
environment" warning.

Imports gymnasium only.
"""
from __future__ import annotations

from functools import partial
from typing import Any

import gymnasium

__all__ = ["HOUSEHOLD_ID", "MAX_EPISODE_STEPS", "SCENE_IDS", "register", "release"]

#: scene name -> env id of the shipped scenes
SCENE_IDS = {"kitchen": "LLfTC-Kitchen-v0", "kitchen_island": "LLfTC-KitchenIsland-v0",
             "dining": "LLfTC-Dining-v0", "living": "LLfTC-Living-v0", "studio": "LLfTC-Studio-v0"}
#: any scene file: ``gymnasium.make(HOUSEHOLD_ID, layout="path/to/scene.yaml")``
HOUSEHOLD_ID = "LLfTC-Household-v0"
#: the ``max_episode_steps`` household registers every scene with: the paper's budget of 200
#: actions per episode (one episode step is one verb, see ``llftc_bench.sim.verbs.VerbWrapper``)
MAX_EPISODE_STEPS = 200

_placeholders: dict[str, gymnasium.envs.registration.EnvSpec] = {}


def _make(env_id: str, **kwargs: Any):
    from mani_skill.utils.registration import make

    import llftc_bench.sim.household  # noqa: F401 - registers the scenes with ManiSkill

    return make(env_id, **kwargs)


def _make_vec(env_id: str, **kwargs: Any):
    from mani_skill.utils.registration import make_vec

    import llftc_bench.sim.household  # noqa: F401

    return make_vec(env_id, **kwargs)


def register() -> None:
    """Register a placeholder for each scene id (and :data:`HOUSEHOLD_ID`) that gymnasium
    does not know yet; ids already registered (household imported) are left alone."""
    registry = gymnasium.envs.registration.registry
    for env_id in (HOUSEHOLD_ID, *SCENE_IDS.values()):
        if env_id in registry:
            continue
        gymnasium.register(
            env_id,
            entry_point=partial(_make, env_id),
            vector_entry_point=partial(_make_vec, env_id),
            max_episode_steps=MAX_EPISODE_STEPS,
            disable_env_checker=True,
            additional_wrappers=(gymnasium.envs.registration.WrapperSpec(
                "MSTimeLimit", "mani_skill.utils.registration:TimeLimitWrapper",
                {"max_episode_steps": MAX_EPISODE_STEPS}),),
        )
        _placeholders[env_id] = registry[env_id]


def release() -> None:
    """Remove the placeholders that are still in gymnasium's registry (household calls this
    just before it registers the real scenes)."""
    registry = gymnasium.envs.registration.registry
    for env_id, spec in list(_placeholders.items()):
        if registry.get(env_id) is spec:
            del registry[env_id]
        del _placeholders[env_id]
