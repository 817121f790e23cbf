"""Joint: the multi-task upper reference; trains on every task's data gathered so far, at once.

Follows the "multi-task"/"joint" reference of the continual-learning literature (e.g.
Chaudhry et al. 2019, A-GEM, section 6: "a model trained jointly on all tasks"). How it
differs from :mod:`er` in this single-buffer protocol: ER trains on what the buffer holds
now (``capacity`` entries, B-ranked, so old tasks may have been ejected); joint IGNORES the
capacity: at every update it adds the buffer's entries to its own unbounded archive
(deduplicated by the buffer's ``seq``) and trains on the whole archive, every task at once.
So its data is every entry that survived at least one shrink, a superset of ER's. It does
not see pairs ejected by the shrink right after their own episode (the trainer shrinks
before it updates). The archive grows by at most ``capacity`` per update and is saved in
the state dict.
"""
from __future__ import annotations

from typing import Any

import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import ENTRY_KEYS, SEQ, SharedBuffer
from llftc_bench.methods.base import Method


class Joint(Method):
    """Trains on an unbounded archive of every entry the buffer held at any update."""

    name = "joint"

    def __init__(self, net: torch.nn.Module, **base: Any) -> None:
        super().__init__(net, **base)
        self.archive: TensorDict | None = None

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        current = buffer.entries()
        if self.archive is None:
            self.archive = current.clone()
        else:
            new = current[~torch.isin(current.get(SEQ), self.archive.get(SEQ))]
            self.archive = torch.cat([self.archive, new], dim=0)
        return self.archive

    def extra_state(self) -> dict:
        if self.archive is None:
            return {"archive": None}
        return {"archive": {k: self.archive.get(k).clone() for k in ENTRY_KEYS}}

    def load_extra_state(self, state: dict) -> None:
        arc = state["archive"]
        self.archive = None if arc is None else TensorDict(
            {k: v.clone() for k, v in arc.items()}, batch_size=[arc[SEQ].shape[0]])
