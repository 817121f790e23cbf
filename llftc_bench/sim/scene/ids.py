"""The household scenes' gymnasium ids and their episode budget: plain data, no imports.

Both the light placeholders of :mod:`.registration` (``import llftc_bench``) and the real
ManiSkill registrations of :mod:`.household` read them, and the first imports the second
when an env is made, so the ids sit below both rather than in either.
"""
from __future__ import annotations

__all__ = ["HOUSEHOLD_ID", "MAX_EPISODE_STEPS", "SCENE_IDS"]

#: scene name -> env id of the shipped scenes
SCENE_IDS = {"kitchen": "LLfTC-Kitchen-v0", "kitchen_island": "LLfTC-KitchenIsland-v0",
             "dining": "LLfTC-Dining-v0", "living": "LLfTC-Living-v0", "studio": "LLfTC-Studio-v0"}
#: any scene file: ``gymnasium.make(HOUSEHOLD_ID, layout="path/to/scene.yaml")``
HOUSEHOLD_ID = "LLfTC-Household-v0"
#: the ``max_episode_steps`` household registers every scene with: the paper's budget of 200
#: actions per episode (one episode step is one verb, see ``llftc_bench.sim.actions.verbs.VerbWrapper``)
MAX_EPISODE_STEPS = 200
