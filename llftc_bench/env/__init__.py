"""The environment layer: a task (a scene with a goal task) as a TorchRL environment.

It owns :class:`~.llftc_env.LLfTCEnv` (TorchRL ``EnvBase`` over one scene and one goal
task, with snapshots for simulating candidate actions and a public switch of the
simulator's backends, ``LLfTCEnv.using``), the test episodes' starts (:mod:`.start`), the
observation extras (:mod:`.observation`), the breadth-first oracle planner (:mod:`.planner`)
and the reachable-positions lattice (:mod:`.navgrid`). The goal tasks it runs come from
:mod:`llftc_bench.sim.goals`. It imports :mod:`llftc_bench.sim` and no other
``llftc_bench`` package but :mod:`llftc_bench.resources`.
"""
