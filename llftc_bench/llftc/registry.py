"""The LLfTC package's registries, importable without torch: the config's names are checked
against them before anything is built (:class:`~llftc_bench.registry.LazyRegistry`).

- :data:`FEATURE_SETS`: ``policy.features``, each set's components in vector order
  (:mod:`llftc_bench.llftc.features` computes them);
- :data:`INITIAL_POLICIES`: ``policy.initial``, the initial policy pi's classes
  (:mod:`llftc_bench.llftc.initial_policy`);
- :data:`SELECTIONS`: ``buffer.selection``, the shared buffer's selection rules, the
  default first (:mod:`llftc_bench.llftc.selection`).
"""
from __future__ import annotations

from llftc_bench.registry import LazyRegistry

#: name -> components, in vector order
FEATURE_SETS: dict[str, tuple[str, ...]] = {
    "paper": ("x", "y", "z"),
    "default": ("x", "y", "z", "cos_heading", "sin_heading"),
    "gaze": ("x", "y", "z", "cos_heading", "sin_heading", "head_tilt"),
    "egocentric": ("ranges", "cos_heading", "sin_heading", "target_vec", "target_reachable", "holding"),
    "egocentric_seen": ("ranges", "cos_heading", "sin_heading", "target_rel", "target_seen", "target_reachable",
                        "holding"),
    "goal": ("ranges", "cos_heading", "sin_heading", "target_vec", "target_reachable", "holding", "goal"),
}

_POLICY = "llftc_bench.llftc.initial_policy"
#: name -> initial policy class; the config's ``policy.initial`` picks one
INITIAL_POLICIES = LazyRegistry({"rrt": f"{_POLICY}:RRTPolicy", "random": f"{_POLICY}:RandomPolicy",
                                 "rrt_paper": f"{_POLICY}:PaperRRTPolicy", "rrt_focused": f"{_POLICY}:FocusedRRTPolicy"})

_SELECTION = "llftc_bench.llftc.selection"
#: the selection rules by name, the default first
SELECTIONS = LazyRegistry({"b": f"{_SELECTION}:BRanked", "b_balanced": f"{_SELECTION}:BBalanced",
                           "reservoir": f"{_SELECTION}:Reservoir", "ring": f"{_SELECTION}:Ring"})

__all__ = ["FEATURE_SETS", "INITIAL_POLICIES", "SELECTIONS"]
