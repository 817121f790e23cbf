"""pi_theta as a TorchRL policy: a ``TensorDictSequential`` of three ``TensorDictModule``\\ s.

:func:`pi_theta_policy` reads an :class:`~llftc_bench.env.llftc_env.LLfTCEnv` observation
and writes the greedy action, so ``env.rollout(n, policy=pi_theta_policy(net, "paper"))``
runs pi_theta alone as a plain TorchRL policy (also through a ``TransformedEnv`` that keeps
the observation keys). The keys, in the order the modules read and write them:

=================  ==========================  =====================================================
key                shape, dtype                meaning
=================  ==========================  =====================================================
``agent_pos`` ...  see :mod:`llftc_bench.sim.state` the pose keys :class:`FeatureModule` reads
``features``       (D,) f32                    :data:`FEATURES`: pi_theta's input, feature set of
                                               :mod:`llftc_bench.llftc.features` (the buffer's key)
``logits``         (16,) f32                   :data:`LOGITS`: the MLP's verb scores
``action_mask``    (16,) bool                  the mask the greedy choice obeys (default: the env's
                                               :data:`~llftc_bench.env.llftc_env.ACTION_MASK`)
``object_mask``    (16, N) bool                the env's :data:`~llftc_bench.env.llftc_env.OBJECT_MASK`
``action``         () int64                    the arg-max verb among the mask's True entries
``object``         () int64                    the first object valid with that verb (by ``object_mask``;
                                               0 where the mask is absent or the verb takes none)
=================  ==========================  =====================================================

The benchmark's test actor (:class:`~llftc_bench.agents.actors.GreedyActor`) runs the same
modules with its own mask (every verb but ``Done`` and the verbs that just failed in this
state, paper section 3.4) and picks the object itself (the sub-goal's target).
"""
from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential

from llftc_bench.env.llftc_env import ACTION_MASK, OBJECT_MASK
from llftc_bench.env.observation import EXTRA_KEYS
from llftc_bench.llftc.buffer import FEATURES
from llftc_bench.llftc.features import feature_dim, features, needs_extras
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.sim import state as S

LOGITS = "logits"
#: the action keys the policy writes (those of the env's action spec)
ACTION, OBJECT = "action", "object"

__all__ = ["FEATURES", "LOGITS", "FeatureModule", "MaskedGreedy", "pi_theta_policy"]


class FeatureModule(TensorDictModuleBase):
    """State keys -> :data:`FEATURES` (feature set ``feature_set``), on one state or a batch."""

    def __init__(self, feature_set: str):
        super().__init__()
        feature_dim(feature_set)  # an unknown name fails here, with the list of names
        self.feature_set = feature_set
        # what the pose sets read, plus the observation extras for the sets that read them
        self.in_keys = [S.AGENT_POS, S.HEADING, S.HEAD_TILT]
        if needs_extras(feature_set):
            self.in_keys += [S.HELD, S.REACHABLE, *EXTRA_KEYS]
        self.out_keys = [FEATURES]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(FEATURES, features(tensordict, self.feature_set))
        return tensordict


class MaskedGreedy(TensorDictModuleBase):
    """(:data:`LOGITS`, ``mask_key``) -> ``action`` = arg-max of the logits over the True
    entries of the mask, and ``object`` = the first object the env's ``object_mask`` allows
    with it (0 without one). ValueError when the mask allows nothing."""

    def __init__(self, mask_key: str = ACTION_MASK, object_mask_key: str | None = OBJECT_MASK):
        super().__init__()
        self.mask_key, self.object_mask_key = mask_key, object_mask_key
        self.in_keys = [LOGITS, mask_key] + ([object_mask_key] if object_mask_key else [])
        self.out_keys = [ACTION, OBJECT]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        logits, mask = tensordict.get(LOGITS), tensordict.get(self.mask_key)
        if not bool(mask.any(-1).all()):
            raise ValueError(f"{self.mask_key!r} allows no verb; allow at least one")
        verb = torch.argmax(logits.masked_fill(~mask, float("-inf")), dim=-1)
        obj = torch.zeros_like(verb)
        if self.object_mask_key is not None and self.object_mask_key in tensordict.keys():
            rows = tensordict.get(self.object_mask_key).gather(
                -2, verb[..., None, None].expand(*verb.shape, 1, tensordict.get(self.object_mask_key).shape[-1]))
            obj = torch.argmax(rows.squeeze(-2).to(torch.int8), dim=-1)  # first True (0 if none)
        tensordict.set(ACTION, verb)
        tensordict.set(OBJECT, obj)
        return tensordict


def pi_theta_policy(net: PolicyNet, feature_set: str, mask_key: str = ACTION_MASK,
                    object_mask_key: str | None = OBJECT_MASK) -> TensorDictSequential:
    """pi_theta as a greedy TorchRL policy: features -> logits -> masked arg-max (module docstring)."""
    return TensorDictSequential(FeatureModule(feature_set),
                                TensorDictModule(net, in_keys=[FEATURES], out_keys=[LOGITS]),
                                MaskedGreedy(mask_key, object_mask_key))

