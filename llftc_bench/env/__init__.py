"""The environment layer: a task (a scene with a goal task) as a TorchRL environment.

It owns :class:`~.llftc_env.LLfTCEnv` (TorchRL ``EnvBase`` over one scene and one goal
task, with snapshots for simulating candidate actions and a public switch of the
simulator's backends, ``LLfTCEnv.using``), the goal tasks (:mod:`.goals`: parsing,
validation against a scene's catalog, completion predicates; :mod:`.tasks` keeps their
old names), the breadth-first oracle planner (:mod:`.planner`) and the reachable-positions
lattice (:mod:`.navgrid`). It imports :mod:`llftc_bench.sim` and no other ``llftc_bench``
package.
"""
