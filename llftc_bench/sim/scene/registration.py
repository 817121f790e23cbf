"""The gymnasium ids of the household scenes, registered by ``import llftc_bench`` without
importing ManiSkill, SAPIEN or torch (a few milliseconds, against ~3 s for
:mod:`llftc_bench.sim.scene.household`).

ManiSkill registers an env with ``mani_skill.utils.registration.register_env``: an entry in
its own ``REGISTERED_ENVS`` (used by ``mani_skill.utils.registration.make``) and a
``gymnasium.register`` whose entry point is ``partial(make, env_id=uid)``, with
``disable_env_checker=True`` and ManiSkill's ``TimeLimitWrapper`` as an additional wrapper.
:func:`register` puts a placeholder with the same settings into gymnasium's registry whose
entry point first imports :mod:`llftc_bench.sim.scene.household`, then calls ManiSkill's
``make``, so ``gymnasium.make("LLfTC-Kitchen-v0", ...)`` after ``import llftc_bench`` builds
the same env, wrapped the same way, as after ``import llftc_bench.sim.scene.household``.
Importing ``household`` removes the placeholders (every id of :mod:`.ids` that ManiSkill has not
registered) before its own ``register_env`` calls, so ManiSkill's registrations replace them
without gymnasium's "Overriding environment" warning; household needs nothing of this module
for it, so only this module imports the other (household, when an env is made).

Imports gymnasium and :mod:`.ids` only.
"""
from __future__ import annotations

from functools import partial
from typing import Any

import gymnasium

from llftc_bench.sim.scene.ids import HOUSEHOLD_ID, MAX_EPISODE_STEPS, SCENE_IDS

__all__ = ["register"]


def _make(env_id: str, **kwargs: Any):
    from mani_skill.utils.registration import make

    import llftc_bench.sim.scene.household  # noqa: F401 - registers the scenes with ManiSkill

    return make(env_id, **kwargs)


def _make_vec(env_id: str, **kwargs: Any):
    from mani_skill.utils.registration import make_vec

    import llftc_bench.sim.scene.household  # noqa: F401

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
