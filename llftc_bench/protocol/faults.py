"""Simulator faults: a physically impossible state ends the episode as a failure.

The trainer checks :func:`simulator_fault` once per action (``run_episode``'s ``on_step``):
an object below the floor or out of the room, a non-finite or out-of-room robot state. The
episode then ends as a failure with the fault as its ``reason``; the run goes on.
"""
from __future__ import annotations

import numpy as np

from llftc_bench.env.llftc_env import LLfTCEnv
from llftc_bench.sim import state as S

#: how far (m) an object or the robot base may be outside the room's floor before it is a fault
ROOM_MARGIN = 0.25
#: an object whose centre is this far (m) below the floor has fallen through it
FLOOR_MARGIN = 0.05


def simulator_fault(env: LLfTCEnv) -> str | None:
    """Why ``env``'s current state is physically impossible, or None when it is fine.

    Reads only the state TensorDict (``env.state``, already read after each action), as numpy
    views, so it costs microseconds: a non-finite robot pose or object position ("diverged"), the robot
    base or a pickable object more than :data:`ROOM_MARGIN` outside the floor ("left the
    room"), a pickable object's centre more than :data:`FLOOR_MARGIN` below the floor ("fell
    through the floor").
    """
    st = env.state
    base = np.concatenate([st[S.AGENT_POS].numpy().reshape(-1), st[S.HEADING].numpy().reshape(-1)])
    if not np.isfinite(base).all():
        return f"simulator fault: the robot state diverged (agent_pos, heading = {base.tolist()})"
    x0, y0, x1, y1 = env.room_bounds
    m = ROOM_MARGIN
    x, y = float(base[0]), float(base[1])
    if not (x0 - m <= x <= x1 + m and y0 - m <= y <= y1 + m):
        return (f"simulator fault: the robot base left the room: at ({x:.2f}, {y:.2f}), the floor spans "
                f"({x0:.2f}, {y0:.2f}) to ({x1:.2f}, {y1:.2f})")
    pos = st[S.OBJECT_POS].numpy()
    bad = ~np.isfinite(pos).all(axis=-1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        return f"simulator fault: the state of {env.object_names[i]!r} diverged (position {pos[i].tolist()})"
    for i, name in enumerate(env.layout.objects):  # pickables come first in object_names
        px, py, pz = (float(v) for v in pos[i])
        if pz < -FLOOR_MARGIN:
            return f"simulator fault: {name!r} fell through the floor (z = {pz:.2f} m at ({px:.2f}, {py:.2f}))"
        if not (x0 - m <= px <= x1 + m and y0 - m <= py <= y1 + m):
            return (f"simulator fault: {name!r} left the room: at ({px:.2f}, {py:.2f}, {pz:.2f}), the floor spans "
                    f"({x0:.2f}, {y0:.2f}) to ({x1:.2f}, {y1:.2f})")
    return None
