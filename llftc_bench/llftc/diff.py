"""The difference function diff(s1, s2) of the paper's Eq. 1 (section 3.3).

It compares two states of one scene (state TensorDicts, keys in
:mod:`llftc_bench.sim.state`) and is the building block of the optimality function B
(:mod:`llftc_bench.llftc.optimality`).
"""
from __future__ import annotations

import torch
from tensordict import TensorDictBase

from llftc_bench.sim import state as S

#: weight of each object seen in one state but not the other (Eq. 1's factor 10)
VISIBLE_WEIGHT = 10.0


def diff(s1: TensorDictBase, s2: TensorDictBase, *, visible_weight: float = VISIBLE_WEIGHT) -> float:
    """diff(s1, s2) of Eq. 1: how far apart two states of the same scene are.

    ``diff = |p1 - p2| + visible_weight * |V1 symmetric-difference V2| + sum_{i in V1 & V2} |o1_i - o2_i|``

    with ``p`` the agent position (``agent_pos``, x, y, z), ``V`` the visible set
    (``visible``) and ``o_i`` object ``i``'s position (``object_pos``); all distances
    Euclidean in 3-D, computed in float64. Heading, tilt, reachability, held and
    articulation state do not enter (as in the paper).

    Choices where the paper's text and its intent disagree:

    - Visible-set term: Eq. 1 as printed writes ``|V1| + |V2| - |V1 u V2|``, which is
      the size of the *intersection* ``|V1 n V2|``: it would make two identical states
      with something in view differ (diff(s, s) = 10 |V| > 0), contradicting the paper's
      own "if diff = 0, the states are considered the same". The *symmetric difference*
      is used instead: ``|V1 u V2| - |V1 n V2| = 2|V1 u V2| - |V1| - |V2|``, so
      diff(s, s) = 0.
    - Object term: Eq. 1's sum is printed over ``|V1 u V2|`` (with its limits swapped).
      An object seen in only one state has no observed position in the other and is
      already counted by the visible-set term, so the sum runs over the objects visible
      in both (the intersection).

    Properties (tested): diff(s, s) = 0, diff(s1, s2) = diff(s2, s1), diff >= 0.

    Raises ValueError when the two states have different numbers of objects (states of
    different scenes cannot be compared).
    """
    v1 = s1[S.VISIBLE].bool()
    v2 = s2[S.VISIBLE].bool()
    if v1.shape != v2.shape:
        raise ValueError(
            f"diff: the states have {tuple(v1.shape)} and {tuple(v2.shape)} visible flags; "
            "both must come from the same scene (one flag per entry of its object_names)")
    p1 = s1[S.AGENT_POS].to(torch.float64)
    p2 = s2[S.AGENT_POS].to(torch.float64)
    agent_term = torch.linalg.vector_norm(p1 - p2)
    visible_term = visible_weight * (v1 ^ v2).sum()
    common = v1 & v2
    o1 = s1[S.OBJECT_POS].to(torch.float64)[common]
    o2 = s2[S.OBJECT_POS].to(torch.float64)[common]
    object_term = torch.linalg.vector_norm(o1 - o2, dim=-1).sum()
    return float(agent_term + visible_term + object_term)
