"""pi_theta, the learned policy (paper section 3.3 "Learnable Policy" and Table 1).

Table 1: an MLP with 2 hidden layers of 100 units, 3 inputs, 25 outputs, trained with
cross entropy at lr 0.001. Departures: the outputs are the benchmark's action vocabulary
(``vocabulary.NUM_ACTIONS`` = 16 verbs; the paper's 25 are AI2-THOR's verbs and its code
has 27 with one duplicated); the inputs are a feature set of
:mod:`llftc_bench.llftc.features` (``paper`` = 3). The hidden activation is ReLU (the
paper does not name one). The network scores verbs only: the object of an interaction
is chosen by the caller (e.g. the goal target). Training is done by the methods.
"""
from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS


class PolicyNet(nn.Module):
    """MLP ``in_features -> hidden[0] -> ... -> n_actions`` logits, ReLU between layers."""

    def __init__(self, in_features: int, n_actions: int = NUM_ACTIONS, hidden: Sequence[int] = (100, 100)):
        super().__init__()
        if in_features < 1 or n_actions < 1 or any(h < 1 for h in hidden):
            raise ValueError(f"PolicyNet: sizes must be positive, got in_features={in_features}, "
                             f"n_actions={n_actions}, hidden={tuple(hidden)}")
        self.in_features = in_features
        self.n_actions = n_actions
        layers: list[nn.Module] = []
        width = in_features
        for h in hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, n_actions))
        self.mlp = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits ``(..., n_actions)`` for features ``(..., in_features)``."""
        return self.mlp(x)

    @torch.no_grad()
    def greedy(self, features: torch.Tensor, valid_mask: torch.Tensor | None = None) -> int:
        """The arg-max verb index for one feature vector ``(in_features,)``.

        ``valid_mask`` (bool, ``(n_actions,)``) restricts the choice to True entries (e.g.
        to skip an action that just failed). Raises ValueError if it allows nothing or a
        shape is wrong.
        """
        if features.shape != (self.in_features,):
            raise ValueError(f"greedy: expected one feature vector of shape ({self.in_features},), "
                             f"got {tuple(features.shape)}; call forward() for batches")
        logits = self.forward(features.to(torch.float32))
        if valid_mask is not None:
            valid_mask = torch.as_tensor(valid_mask, dtype=torch.bool)
            if valid_mask.shape != (self.n_actions,):
                raise ValueError(f"greedy: valid_mask must have shape ({self.n_actions},), got {tuple(valid_mask.shape)}")
            if not valid_mask.any():
                raise ValueError("greedy: valid_mask allows no action; allow at least one")
            logits = logits.masked_fill(~valid_mask, float("-inf"))
        return int(torch.argmax(logits))
