"""Random: no learning; the test acts with uniformly random valid actions; the floor of the table.

No reference (the customary chance baseline). ``update`` is a no-op; ``test_policy =
"random"`` tells the trainer to act with :meth:`RandomMethod.sample_action`, whose generator
is seeded by ``seed`` and saved in the state dict.
"""
from __future__ import annotations

import torch

from llftc_bench.methods.base import Method


class RandomMethod(Method):
    """No learning; :meth:`sample_action` draws uniformly among the valid actions."""

    name = "random"
    learns = False
    test_policy = "random"

    def sample_action(self, valid: torch.Tensor) -> int:
        """A uniformly random index among ``valid`` (bool, shape (num_actions,) or (num_candidates,)).

        Raises ValueError when nothing is valid (the caller must then end the episode).
        """
        if valid.dtype != torch.bool or valid.dim() != 1:
            raise ValueError(f"valid has dtype {valid.dtype} shape {tuple(valid.shape)}: expected a 1-D bool mask")
        idx = torch.nonzero(valid.cpu()).flatten()
        if idx.numel() == 0:
            raise ValueError("valid has no True entry: no action can be executed; end the episode instead")
        return int(idx[torch.randint(idx.numel(), (1,), generator=self.generator)])
