"""The optimality function B(s, a) of the paper's Eq. 2 (section 3.3), as a cost.

B ranks executed (s, a) pairs: the buffer keeps the lowest-B pairs when it shrinks
(section 3.4, "eject pairs ... with the highest B values") and the test loop executes
the candidate with the lowest B (Eq. 4, an argmin). Lower is better everywhere.
"""
from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from llftc_bench.llftc.diff import VISIBLE_WEIGHT
from llftc_bench.sim import state as S
from llftc_bench.sim.actions.vocabulary import IRREVERSIBLE, MOVEMENT, TAKES_OBJECT, Action
from llftc_bench.sim.goals import SubGoal

#: floor (m) on the agent-to-goal-object distance that normalises a move's B; guards the
#: division when the agent stands at (or within a few cm of) the object's reference point,
#: where "progress per metre still to go" has no meaning. With it a move's |B| is at most
#: |change of diff| / 0.1.
MIN_GOAL_DISTANCE = 0.1


def _target_index(subgoal: SubGoal, object_names: tuple[str, ...]) -> int:
    try:
        return object_names.index(subgoal.target)
    except ValueError:
        raise ValueError(
            f"sub-goal {subgoal.describe()} targets {subgoal.target!r}, which is not in the scene's "
            f"object_names {list(object_names)}; validate the task against the scene (sim.goals.validate_goal)"
        ) from None


def goal_state(state: TensorDictBase, subgoal: SubGoal, object_names: tuple[str, ...]) -> TensorDictBase:
    """The goal state of Eq. 2 for ``subgoal``, built from the current ``state``.

    The paper uses a "goalState" without defining it. Here it is the current state changed
    only in what the sub-goal needs: the agent at the target object, with the target
    visible and reachable:

    - ``agent_pos`` = the target's ``object_pos`` (all of x, y, z), so diff's position
      term is exactly the distance that normalises B (Eq. 2's denominator);
    - ``visible`` / ``reachable`` = the current sets plus the target, so diff's visible-set
      term charges 10 for an unseen target and 10 for every object that came into or went
      out of view. A goal state with only the target visible would charge 10 for every
      other visible object, so B would reward turning to face blank walls;
    - ``object_pos``, ``heading``, ``head_tilt``, ``held``, ``is_open``, ``is_on`` are
      copied from ``state`` (diff ignores all but ``object_pos``; copying positions makes
      the commonly-visible term measure only how far the target itself has moved).

    The target is ``subgoal.target``: the object itself, or the receptacle for Put.
    Returns a new TensorDict; ``state`` is not modified.
    """
    i = _target_index(subgoal, object_names)
    goal = state.clone()
    goal[S.AGENT_POS] = state[S.OBJECT_POS][i].to(state[S.AGENT_POS].dtype).clone()
    goal[S.VISIBLE] = state[S.VISIBLE].clone()
    goal[S.VISIBLE][i] = True
    goal[S.REACHABLE] = state[S.REACHABLE].clone()
    goal[S.REACHABLE][i] = True
    return goal


def optimality(state: TensorDictBase, verb: Action, next_state: TensorDictBase, subgoal: SubGoal,
               object_names: tuple[str, ...], *, completes_goal: bool, obj_index: int = -1,
               succeeded: bool = True) -> float:
    """B(s, a) of Eq. 2 as a cost (lower is better) for executing ``verb`` in ``state``.

    ``next_state`` is the state after the action (pi(s, a) in Eq. 2), ``obj_index`` the
    action's object (an index into ``object_names``; required for verbs in
    ``TAKES_OBJECT``, ignored otherwise), ``succeeded`` whether the simulator executed
    it, ``completes_goal`` whether the sub-goal holds afterwards. The cases, in order:

    1. failed action (``succeeded=False``): ``+inf``. *A choice here* (the paper is silent;
       its training discards failed actions): a failed action changes nothing, so a move
       would otherwise score 0 and beat every move away from the goal; +inf ranks it
       after every executed action, so it is never kept in the buffer nor chosen at test
       while an executed candidate exists (if all candidates fail, all tie at +inf and the
       caller must re-ask pi).
    2. irreversible verb (``vocabulary.IRREVERSIBLE``: Done, DropHandObject; Eq. 2's
       "Undoable Action", i.e. un-doable): ``0`` if it ``completes_goal``, else ``+inf``.
    3. movement verb (``vocabulary.MOVEMENT``, Eq. 2's "MovementType", LookUp/LookDown
       included)::

           B = (diff(s', g) - diff(s, g)) / max(|p_s - o_goal|, MIN_GOAL_DISTANCE)

       with ``g = goal_state(state, subgoal, object_names)`` (from the state *before* the
       action, so both diffs use one goal), ``p_s`` the agent position and ``o_goal`` the
       target object's position in ``state``. Negative = progress toward the goal.
       **Sign**: Eq. 2 as printed is ``diff(s, g) - diff(s', g)`` (positive = progress),
       the opposite of its own use: Eq. 4 takes the argmin of B and section 3.4 ejects the
       highest-B pairs, both of which only make sense when low B is good. The numerator
       is flipped so B is a cost consistently. **Zero distance**: the denominator is
       floored at ``MIN_GOAL_DISTANCE`` (0.1 m).
    4. interaction (``vocabulary.TAKES_OBJECT``): ``0`` if ``obj_index`` is reachable in
       ``state`` (Eq. 2's "obj in Reachable Objects"), else ``+inf`` (*a choice here*: the
       paper leaves it undefined; the simulator refuses such an action, so it is treated
       like case 1). Eq. 2's "MoveObject" (AI2-THOR's verb) has no verb here; PutObject,
       its nearest, falls under this case (the receptacle must be reachable).

    ``completes_goal`` changes only case 2: a goal-completing interaction has B = 0 as in
    the paper. Note for the test loop: an argmin over B alone prefers a progress move
    (B < 0) to the goal-completing PickupObject (B = 0); Eq. 4's text ("take the action
    that is successful or has the highest benefit") puts a completing candidate first,
    which the caller must do before comparing B.

    Raises ValueError for an interaction without a valid ``obj_index``.
    """
    verb = Action(verb)
    if not succeeded:
        return math.inf
    if verb in IRREVERSIBLE:
        return 0.0 if completes_goal else math.inf
    if verb in MOVEMENT:
        return _movement_cost(state, next_state, _target_index(subgoal, object_names))
    if verb in TAKES_OBJECT:
        n = state[S.REACHABLE].shape[-1]
        if not 0 <= obj_index < n:
            raise ValueError(
                f"optimality: {verb.name} takes an object but obj_index={obj_index}; pass obj_index= the "
                f"action's object as an index into object_names (0..{n - 1})")
        return 0.0 if bool(state[S.REACHABLE][obj_index]) else math.inf
    raise ValueError(f"optimality: verb {verb.name} is in no case of Eq. 2 (movement, interaction, irreversible)")


def _movement_cost(state: TensorDictBase, next_state: TensorDictBase, i: int) -> float:
    """Case 3 of :func:`optimality`, ``(diff(s', g) - diff(s, g)) / max(|p_s - o_goal|, MIN_GOAL_DISTANCE)``
    with ``g = goal_state(...)`` of target ``i``, without building ``g``: the same torch
    operations on the same float64 values as :func:`diff` (so the same bits; tested), minus
    the copies. ``diff(s, g)`` has no object term (``g`` copies ``s``'s positions: a sum of
    zeros) and its position term is the distance of the denominator."""
    o = state[S.OBJECT_POS].to(torch.float64)
    oi = o[i]
    distance = float(torch.linalg.vector_norm(state[S.AGENT_POS].to(torch.float64) - oi))
    seen = state[S.VISIBLE].bool()
    before = distance + VISIBLE_WEIGHT * (0 if bool(seen[i]) else 1)  # diff(s, g)
    goal_seen = seen.clone()
    goal_seen[i] = True
    v1 = next_state[S.VISIBLE].bool()
    agent_term = torch.linalg.vector_norm(next_state[S.AGENT_POS].to(torch.float64) - oi)
    visible_term = VISIBLE_WEIGHT * (v1 ^ goal_seen).sum()
    common = v1 & goal_seen
    object_term = torch.linalg.vector_norm(next_state[S.OBJECT_POS].to(torch.float64)[common] - o[common], dim=-1).sum()
    after = float(agent_term + visible_term + object_term)  # diff(s', g)
    return (after - before) / max(distance, MIN_GOAL_DISTANCE)
