"""The simulator's registries: :data:`NAVIGATION_BACKENDS` and :data:`GRASP_BACKENDS` (the
config's ``env.navigation`` and ``env.grasp``), known by name without importing SAPIEN
(:class:`~llftc_bench.registry.LazyRegistry`).
"""
from __future__ import annotations

from llftc_bench.registry import LazyRegistry

#: name -> navigation backend class, in the order the config lists them
NAVIGATION_BACKENDS = LazyRegistry({"physical": "llftc_bench.sim.robot.navigation:PhysicalNavigation",
                                    "teleport": "llftc_bench.sim.robot.navigation:TeleportNavigation"})
#: name -> grasp backend class, in the order the config lists them
GRASP_BACKENDS = LazyRegistry({"magic": "llftc_bench.sim.robot.grasp:MagicGrasp",
                               "physical": "llftc_bench.sim.robot.grasp:PhysicalGrasp"})

__all__ = ["GRASP_BACKENDS", "NAVIGATION_BACKENDS"]
