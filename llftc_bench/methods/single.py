"""Single: a fresh network per task, trained on that task's data alone.

The single-task reference of Continual World (Wolczyk, Zajac, Pascanu, Kucinski, Milos,
NeurIPS 2021, "Continual World: A Robotic Benchmark For Continual Reinforcement Learning",
section 3: each task learned by its own model from scratch, the reference its forward
transfer is measured against) and the plasticity ceiling here: nothing is shared between
tasks, so nothing is forgotten and nothing transfers.

Task k has its own network and its own optimizer (state included). Network k starts from a
fixed init: a copy of the template (the ``net`` the method is built with) whose modules'
``reset_parameters`` are re-drawn under ``torch.manual_seed(init_seed(seed, k))`` inside
``torch.random.fork_rng`` (the global generator is left as it was; a parameter of a module
without ``reset_parameters`` keeps the template's value). It is trained on every visit of
task k (in the cyclic protocol: once per epoch, on from where the last visit left it), on the
entries :class:`~llftc_bench.methods.finetune.FineTune` reads: task k's entries of the shared
buffer. A test of task j uses network j (:meth:`Single.net_for`); a task not trained yet is
tested with its fresh network, the one its training will start from.

Departure: "alone" is the data, not the buffer: task k's entries are those the one shared,
B-ranked buffer kept (other tasks' entries compete for its capacity), as for every method.

``state_dict`` carries every network and optimizer made so far and which one is current, so a
resumed run is the uninterrupted one.
"""
from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from llftc_bench.llftc.buffer import SharedBuffer
from llftc_bench.methods.base import Method


def init_seed(seed: int, task: int) -> int:
    """The torch seed of task ``task``'s fresh network in a run of seed ``seed`` (a 32-bit SeedSequence draw)."""
    return int(np.random.SeedSequence([seed, task]).generate_state(1)[0])


class Single(Method):
    """One network and optimizer per task (see the module docstring); ``net`` is the template."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'the single-task reference of Continual World (Wolczyk et al., NeurIPS 2021)'
    trains_on = "a fresh network per task, trained on that task's entries alone: the plasticity ceiling"

    name = "single"

    def __init__(self, net: torch.nn.Module, **base: Any) -> None:
        super().__init__(net, **base)
        self.template = copy.deepcopy(net)
        self.nets: dict[int, torch.nn.Module] = {}
        self.optimizers: dict[int, torch.optim.Optimizer] = {}
        self.current: int | None = None

    def fresh_net(self, task: int) -> torch.nn.Module:
        """Task ``task``'s network as it starts: the template re-initialised from :func:`init_seed`."""
        net = copy.deepcopy(self.template)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(init_seed(self.seed, task))
            for module in net.modules():
                reset = getattr(module, "reset_parameters", None)
                if callable(reset):
                    reset()
        return net

    def _network(self, task: int) -> torch.nn.Module:
        if task not in self.nets:
            net = self.fresh_net(task)
            self.nets[task] = net
            self.optimizers[task] = self.make_optimizer([p for p in net.parameters() if p.requires_grad])
        return self.nets[task]

    def _select(self, task: int) -> None:
        """Make task ``task``'s network and optimizer the ones :meth:`update` trains."""
        self.net = self._network(task)
        self.params = [p for p in self.net.parameters() if p.requires_grad]
        self.optimizer = self.optimizers[task]
        self.current = task

    def net_for(self, task: int) -> torch.nn.Module:
        return self._network(task)

    def before_task(self, task: int, buffer: SharedBuffer) -> None:
        self._select(task)

    def train_entries(self, task: int, buffer: SharedBuffer) -> TensorDict:
        self._select(task)
        return super().train_entries(task, buffer)

    def extra_state(self) -> dict:
        return {"nets": {k: copy.deepcopy(n.state_dict()) for k, n in self.nets.items()},
                "optimizers": {k: copy.deepcopy(o.state_dict()) for k, o in self.optimizers.items()},
                "current": self.current}

    def load_extra_state(self, state: dict) -> None:
        self.nets, self.optimizers = {}, {}
        for k, sd in state["nets"].items():
            self._network(int(k)).load_state_dict(sd)
            self.optimizers[int(k)].load_state_dict(state["optimizers"][k])
        self.current = state["current"]
        if self.current is not None:
            self._select(int(self.current))
