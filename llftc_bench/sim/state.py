"""The state abstraction (paper section 3.1): the one place its TensorDict keys are defined.

A state is an unbatched :class:`tensordict.TensorDict` (``batch_size=[]``) with these
keys. ``N`` is the number of objects of the scene; per-object entries are indexed like
the scene's ``object_names`` (pickable objects first, then the fridge, the light switch
and the furniture, in the order of the scene file).

========================  ==========  =====  ===============================================
key                       shape       dtype  meaning
========================  ==========  =====  ===============================================
``agent_pos``             (3,)        f32    robot base x, y (m, world frame) and head-camera
                                             height z (m)
``heading``               (1,)        f32    base yaw (rad, in (-pi, pi], 0 = +x, CCW)
``head_tilt``             (1,)        f32    head tilt (rad, positive looks down)
``visible``               (N,)        bool   in the head camera's frustum, within
                                             ``visibility_distance`` (1.5 m), not occluded
                                             (PhysX ray cast)
``reachable``             (N,)        bool   visible and within the arm's interaction
                                             distance of the shoulder
``object_pos``            (N, 3)      f32    each object's reference point (world frame):
                                             centre for pickables, handle for the fridge,
                                             plate for the switch, top centre for furniture
``held``                  (N,)        bool   the object in the gripper (at most one True)
``is_open``               (N,)        bool   openable objects whose door is open
``is_on``                 (N,)        bool   toggleable objects that are on
========================  ==========  =====  ===============================================

A state is never changed in place: code that needs a different one builds a new one (as
:func:`~llftc_bench.llftc.optimality.goal_state` does from a clone). The env's snapshots
and the test-time lookahead hold states without copying them, and
:meth:`~llftc_bench.sim.perception.Perception.read` returns keys that are views of two
shared arrays.

Reachable is a subset of visible, as in the paper ("the reachable objects will always be
a subset of visible objects").
"""
from __future__ import annotations

AGENT_POS = "agent_pos"
HEADING = "heading"
HEAD_TILT = "head_tilt"
VISIBLE = "visible"
REACHABLE = "reachable"
OBJECT_POS = "object_pos"
HELD = "held"
IS_OPEN = "is_open"
IS_ON = "is_on"

STATE_KEYS: tuple[str, ...] = (AGENT_POS, HEADING, HEAD_TILT, VISIBLE, REACHABLE, OBJECT_POS,
                               HELD, IS_OPEN, IS_ON)
