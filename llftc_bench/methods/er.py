"""Experience replay: train on the entries of every task in the shared buffer.

Follows ER as in Chaudhry et al. 2019, "On Tiny Episodic Memories in Continual Learning"
(arXiv 1902.10486). Departure: the reference concatenates a current minibatch with an
equally sized memory minibatch; here the shared buffer already mixes the tasks, so one
(mini)batch is drawn from all of its entries, weighted by how many each task has.
"""
from __future__ import annotations

from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.methods.base import Method


class ER(Method):
    """``train_entries`` = every entry of the buffer, all tasks."""

    name = "er"

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        return buffer.entries()
