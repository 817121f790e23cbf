"""The discrete action vocabulary, shared by every scene, policy and method.

Follows AI2-THOR's action names (the paper's section 3.1: movement, interactive
actions and a terminating Done). The order is fixed: an action's index is its class
in pi_theta's output layer, so adding a verb appends it at the end.

Interactive verbs take a target object (an index into the scene's ``object_names``);
movement verbs and ``Done``/``DropHandObject`` ignore it.
"""
from __future__ import annotations

from enum import IntEnum


class Action(IntEnum):
    """One verb of the vocabulary; the integer is its class index."""

    Done = 0
    MoveAhead = 1
    MoveBack = 2
    MoveLeft = 3
    MoveRight = 4
    RotateLeft = 5
    RotateRight = 6
    LookUp = 7
    LookDown = 8
    PickupObject = 9
    PutObject = 10
    DropHandObject = 11
    OpenObject = 12
    CloseObject = 13
    ToggleObjectOn = 14
    ToggleObjectOff = 15


ACTION_NAMES: tuple[str, ...] = tuple(a.name for a in Action)
NUM_ACTIONS = len(Action)

#: verbs that change only the robot's pose or gaze (the paper's "MovementType" in Eq. 2)
MOVEMENT = frozenset({Action.MoveAhead, Action.MoveBack, Action.MoveLeft, Action.MoveRight,
                      Action.RotateLeft, Action.RotateRight, Action.LookUp, Action.LookDown})
#: base motions (a subset of MOVEMENT) that can collide
NAVIGATION = frozenset({Action.MoveAhead, Action.MoveBack, Action.MoveLeft, Action.MoveRight,
                        Action.RotateLeft, Action.RotateRight})
#: verbs whose object argument is used
TAKES_OBJECT = frozenset({Action.PickupObject, Action.PutObject, Action.OpenObject,
                          Action.CloseObject, Action.ToggleObjectOn, Action.ToggleObjectOff})
#: verbs that cannot be undone by another action (Eq. 2's "Undoable Action", i.e. un-doable):
#: Done ends the episode; a dropped object lands on the floor, where nothing can reach it.
IRREVERSIBLE = frozenset({Action.Done, Action.DropHandObject})


