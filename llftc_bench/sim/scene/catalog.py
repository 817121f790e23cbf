"""The object catalog: what kinds of object a scene can hold and what each can do.

Every scene has the same fixtures, one fridge and one light switch; its pickable objects
and its furniture come from its layout file (:mod:`.layout`). This module is the one
place that names object kinds and says which verbs of :mod:`llftc_bench.sim.actions.vocabulary` and which goal
statuses each supports; everything else asks it by capability:

============  ===========================  ==================================================
kind          object name                  capabilities
============  ===========================  ==================================================
``apple``     ``apple`` (a sphere)         pickable
``mug``       ``mug`` (a cylinder)         pickable
``fridge``    ``fridge``                   openable, receptacle (its shelf, behind the door)
``light_switch`` ``light_switch``          toggleable
``table``     the layout's name            receptacle (a top on four legs)
``counter``   the layout's name            receptacle (a solid block)
``sofa``      the layout's name            none (a solid block)
============  ===========================  ==================================================

A piece of furniture's ``receptacle: true/false`` in the layout overrides its kind's
default. A pickable object is named by its kind (a scene has at most one apple).

:func:`llftc_bench.sim.scene.layout.scene_objects` turns a layout into a :class:`SceneObjects`
(there, since a layout is read with this catalog's names): the scene's object names in state order (pickables, the fridge, the light switch, then the furniture in file
order) and the names by capability. It needs no simulator, so a goal task can be checked
against a scene file before anything is built.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from llftc_bench.sim import state as S
from llftc_bench.sim.actions.vocabulary import Action


class Capability(StrEnum):
    """What an object can have done to it; each enables some verbs."""

    PICKABLE = "pickable"
    RECEPTACLE = "receptacle"
    OPENABLE = "openable"
    TOGGLEABLE = "toggleable"


#: the verbs each capability enables, in vocabulary order
CAPABILITY_VERBS: dict[Capability, tuple[Action, ...]] = {
    Capability.PICKABLE: (Action.PickupObject,),
    Capability.RECEPTACLE: (Action.PutObject,),
    Capability.OPENABLE: (Action.OpenObject, Action.CloseObject),
    Capability.TOGGLEABLE: (Action.ToggleObjectOn, Action.ToggleObjectOff),
}
#: capabilities with a two-valued state: (state key of the flag, verb that sets it, verb that clears it)
SWITCHED: dict[Capability, tuple[str, Action, Action]] = {
    Capability.OPENABLE: (S.IS_OPEN, Action.OpenObject, Action.CloseObject),
    Capability.TOGGLEABLE: (S.IS_ON, Action.ToggleObjectOn, Action.ToggleObjectOff),
}


@dataclass(frozen=True)
class PickableKind:
    """A kind of pickable object: its collision shape and colour (sizes: :mod:`.assets`)."""

    name: str
    shape: str  # "sphere" or "cylinder"
    color: tuple[float, float, float, float]


@dataclass(frozen=True)
class FurnitureKind:
    """A kind of furniture: its build (``legs``: a top on four legs, else a solid block)
    and whether objects can be put on it unless the layout says otherwise."""

    name: str
    legs: bool
    receptacle: bool


PICKABLE_KINDS: dict[str, PickableKind] = {
    "apple": PickableKind("apple", "sphere", (0.8, 0.1, 0.1, 1.0)),
    "mug": PickableKind("mug", "cylinder", (0.2, 0.3, 0.9, 1.0)),
}
FURNITURE_KINDS: dict[str, FurnitureKind] = {
    "table": FurnitureKind("table", legs=True, receptacle=True),
    "counter": FurnitureKind("counter", legs=False, receptacle=True),
    "sofa": FurnitureKind("sofa", legs=False, receptacle=False),
}
#: the fixtures every scene has: object name -> capabilities (the first is the openable
#: container, the second the light switch; their names are also their layout keys)
FRIDGE = "fridge"
LIGHT_SWITCH = "light_switch"
FIXTURES: dict[str, frozenset[Capability]] = {
    FRIDGE: frozenset({Capability.OPENABLE, Capability.RECEPTACLE}),
    LIGHT_SWITCH: frozenset({Capability.TOGGLEABLE}),
}
#: names a piece of furniture may not take
RESERVED_NAMES = frozenset({*FIXTURES, *PICKABLE_KINDS})


def fixtures_with(capability: Capability) -> tuple[str, ...]:
    """The fixtures with ``capability``, in :data:`FIXTURES` order."""
    return tuple(n for n, caps in FIXTURES.items() if capability in caps)


@dataclass(frozen=True)
class SceneObjects:
    """What a scene offers a goal task: its object names (state order) and the names by capability."""

    names: tuple[str, ...]
    pickable: frozenset[str]
    openable: frozenset[str]
    toggleable: frozenset[str]
    receptacles: frozenset[str]
    #: the receptacles in layout order: the furniture's, then the fixtures'
    receptacle_names: tuple[str, ...] = ()

    def with_capability(self, capability: Capability | str) -> frozenset[str]:
        """The names of the objects with ``capability``."""
        cap = Capability(capability)
        return self.receptacles if cap is Capability.RECEPTACLE else getattr(self, cap.value)

    def capabilities(self, name: str) -> frozenset[Capability]:
        return frozenset(c for c in Capability if name in self.with_capability(c))

    def verbs(self, name: str) -> tuple[Action, ...]:
        """The verbs object ``name`` supports, in vocabulary order (empty for an unknown name)."""
        caps = self.capabilities(name)
        return tuple(v for c in Capability if c in caps for v in CAPABILITY_VERBS[c])

    @property
    def object_verbs(self) -> dict[str, tuple[Action, ...]]:
        """name -> the verbs it supports, for every object of the scene."""
        return {n: self.verbs(n) for n in self.names}
