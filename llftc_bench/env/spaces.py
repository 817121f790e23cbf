"""The specs of :class:`~llftc_bench.env.llftc_env.LLfTCEnv` and its action masks.

:func:`env_specs` builds the observation, action, reward and done specs of one scene;
:class:`ActionMasks` computes which (verb, object) pairs are valid in a state, the rule of
``LLfTCEnv``'s module docstring (what the policies treat as applicable), and
:func:`sample_valid` draws one of them (``LLfTCEnv.rand_action``).
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, NonTensor, Unbounded

from llftc_bench.env.observation import GOAL as GOAL_KEY
from llftc_bench.env.observation import GOAL_DIM, NUM_RAYS, RANGES, SEEN, SEEN_POS, TARGET
from llftc_bench.sim import state as S
from llftc_bench.sim.actions.vocabulary import MOVEMENT, NUM_ACTIONS, Action

#: observation key: which verbs are valid now, bool ``(NUM_ACTIONS,)``
ACTION_MASK = "action_mask"
#: observation key: with which objects each verb is valid, bool ``(NUM_ACTIONS, N)``
OBJECT_MASK = "object_mask"
#: the verbs whose validity depends on an object's state flag: flag key -> (set verb, clear verb)
_SWITCHED = ((S.IS_OPEN, Action.OpenObject, Action.CloseObject), (S.IS_ON, Action.ToggleObjectOn, Action.ToggleObjectOff))


def env_specs(n_objects: int, n_subgoals: int, extras: bool) -> tuple[Composite, Composite, Unbounded, Composite]:
    """(observation, action, reward, done) specs of a scene with ``n_objects`` objects and a goal
    task of ``n_subgoals`` sub-goals; ``extras``: with the observation extras of
    :mod:`~llftc_bench.env.observation`."""
    n = n_objects
    b = lambda *shape: Categorical(2, shape=shape, dtype=torch.bool)  # noqa: E731
    observation = Composite({
        S.AGENT_POS: Unbounded(shape=(3,), dtype=torch.float32),
        S.HEADING: Bounded(-torch.pi, torch.pi, shape=(1,), dtype=torch.float32),
        S.HEAD_TILT: Unbounded(shape=(1,), dtype=torch.float32),
        S.VISIBLE: b(n), S.REACHABLE: b(n), S.HELD: b(n), S.IS_OPEN: b(n), S.IS_ON: b(n),
        S.OBJECT_POS: Unbounded(shape=(n, 3), dtype=torch.float32),
        "subgoal": Bounded(0, n_subgoals, shape=(1,), dtype=torch.int64),
        **({} if not extras else {
            RANGES: Unbounded(shape=(NUM_RAYS,), dtype=torch.float32),
            GOAL_KEY: Unbounded(shape=(GOAL_DIM,), dtype=torch.float32),
            TARGET: Bounded(0, n - 1, shape=(1,), dtype=torch.int64), SEEN: b(n),
            SEEN_POS: Unbounded(shape=(n, 3), dtype=torch.float32)}),
        ACTION_MASK: b(NUM_ACTIONS), OBJECT_MASK: b(NUM_ACTIONS, n),
        "success": b(1), "fail": b(1), "action_success": b(1),
        "reason": NonTensor(shape=(), example_data=""),
    })
    action = Composite(action=Categorical(NUM_ACTIONS, shape=(), dtype=torch.int64),
                       object=Categorical(n, shape=(), dtype=torch.int64))
    return observation, action, Unbounded(shape=(1,), dtype=torch.float32), Composite(done=b(1), terminated=b(1),
                                                                                     truncated=b(1))


def sample_valid(pairs: torch.Tensor) -> TensorDict:
    """A uniformly random valid verb, then a uniformly random valid object for it, of an
    ``object_mask`` ``pairs``; torch's global generator, as TorchRL's ``rand_action``."""
    verb = torch.multinomial(pairs.any(-1).float(), 1)[0]
    obj = torch.multinomial(pairs[verb].float(), 1)[0]
    return TensorDict({"action": verb, "object": obj})


class ActionMasks:
    """The valid (verb, object) pairs of a state, for one scene's objects and their verbs in
    the object catalog (``object_verbs``)."""

    def __init__(self, object_names: tuple[str, ...], object_verbs: Mapping[str, tuple[Action, ...]]):
        # which verbs each object has in the object catalog, (NUM_ACTIONS, N)
        self._capable_np = np.zeros((NUM_ACTIONS, len(object_names)), dtype=bool)
        for i, name in enumerate(object_names):
            for verb in object_verbs.get(name, ()):
                self._capable_np[int(verb), i] = True
        self._movement_pairs = np.zeros_like(self._capable_np)  # movement verbs: valid with any object
        self._movement_pairs[[int(v) for v in MOVEMENT]] = True

    def __call__(self, st: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
        """``(action_mask, object_mask)`` of state ``st``."""
        pairs = self._movement_pairs.copy()  # numpy on these few small arrays: a few microseconds a step
        held = st[S.HELD].numpy()
        reach = st[S.REACHABLE].numpy() & self._capable_np
        if held.any():
            pairs[int(Action.DropHandObject)] = True
            pairs[int(Action.PutObject)] = reach[int(Action.PutObject)] & ~held
        else:
            pairs[int(Action.PickupObject)] = reach[int(Action.PickupObject)]
        for flag, set_verb, clear_verb in _SWITCHED:
            on = st[flag].numpy()
            pairs[int(set_verb)] = reach[int(set_verb)] & ~on
            pairs[int(clear_verb)] = reach[int(clear_verb)] & on
        pairs = torch.from_numpy(pairs)
        return pairs.any(-1), pairs


__all__ = ["ACTION_MASK", "OBJECT_MASK", "ActionMasks", "env_specs", "sample_valid"]
