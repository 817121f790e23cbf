"""The simulator layer: ManiSkill3/SAPIEN only, nothing of the benchmark's learning.

It owns the scene files (:mod:`.layout`), the object catalog (:mod:`.catalog`: which
kinds of object exist and what each can do), the household scenes built from them
(:mod:`.household`, with what their objects do in :mod:`.props`, :mod:`.assets`;
``import llftc_bench.sim.household`` registers the ``LLfTC-*`` ManiSkill envs), the goal
tasks (:mod:`.goals`: parsing, validation against a scene's catalog, the sub-goal
predicates and the progress through them), the Fetch robot (:mod:`.fetch`), the discrete
action vocabulary (:mod:`.vocabulary`), the episode contract (:mod:`.episode`: the one verb
step of the gymnasium id, the TorchRL env and the trainer, when an episode ends and what a
verb earns), the verb executor (:mod:`.executor`) with its
components, Fetch's drives (:mod:`.drive`) and the scene's snapshots (:mod:`.undo`), and
the navigation (:mod:`.navigation`) and grasp (:mod:`.grasp`) backends that move the robot
with those two, and what the robot perceives (:mod:`.perception`, with the state keys of
:mod:`.state`). It imports no other ``llftc_bench`` package but :mod:`llftc_bench.resources`.
"""
