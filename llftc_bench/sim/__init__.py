"""The simulator layer: ManiSkill3/SAPIEN only, nothing of the benchmark's learning.

It owns the scene files (:mod:`.layout`), the object catalog (:mod:`.catalog`: which
kinds of object exist and what each can do), the household scenes built from them
(:mod:`.household`, :mod:`.assets`; ``import llftc_bench.sim.household`` registers the
``LLfTC-*`` ManiSkill envs), the Fetch robot (:mod:`.fetch`), the discrete action
vocabulary (:mod:`.vocabulary`), the verb executor (:mod:`.executor`) with its navigation
(:mod:`.navigation`) and grasp (:mod:`.grasp`) backends, and what the robot perceives
(:mod:`.perception`, with the state keys of :mod:`.state`). It imports no other
``llftc_bench`` package.
"""
