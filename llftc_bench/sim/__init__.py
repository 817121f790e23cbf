"""The simulator layer: ManiSkill3/SAPIEN only, nothing of the benchmark's learning.

Three rooms and three modules beside them, each named for what it holds:

- :mod:`.scene`: the room and what is in it. The scene files (``layout``), the object
  catalog (``catalog``: which kinds of object exist and what each can do), the primitives a
  room is built from (``assets``), what its objects do once built (``props``), the ManiSkill
  env that builds it (``household``, with ``headless`` for a scene nothing renders), and the
  gymnasium ids (``ids``) with their light placeholders (``registration``: ``import
  llftc_bench`` registers them; ``import llftc_bench.sim.scene.household`` registers the real
  ``LLfTC-*`` ManiSkill envs).
- :mod:`.robot`: Fetch and how it moves. The robot (``fetch``), its drives in PhysX
  (``drive``), the navigation and grasp backends that move it with them (``navigation``,
  ``grasp``; their names in ``backends``), the verb executor (``executor``), and putting the
  scene back after a failed verb (``undo``, over the PhysX snapshot of ``physx_state``).
- :mod:`.actions`: the verbs as an interface. The discrete action vocabulary
  (``vocabulary``), the episode contract (``episode``: the one verb step of the gymnasium id,
  the TorchRL env and the trainer, when an episode ends and what a verb earns) and the verbs
  as a gymnasium action space (``verbs``).
- :mod:`.goals`: goal tasks (parsing, validation against a scene's catalog, the sub-goal
  predicates and the progress through them).
- :mod:`.perception`: what the robot perceives, with the state keys of :mod:`.state`.

No module of ``sim`` imports one that imports it back, type-only and deferred imports
included (tests/test_import_cycles.py). It imports no other ``llftc_bench`` package but the
bottom modules :mod:`llftc_bench.resources` and :mod:`llftc_bench.registry`.
"""
