"""LwF: Learning without Forgetting (Li and Hoiem, ECCV 2016 / TPAMI 2017, section 3, Eq. 2-4).

The data-free contender: it keeps no data of a past task, only a frozen copy of the network
taken when the task changes, and distils that copy's outputs on the current task's states:

    loss = CE(net(x), y) + lambda * KD_T(net(x), frozen(x))  on the current task's minibatch,
    KD_T = - mean_n sum_c softmax(frozen(x_n) / T)_c * log softmax(net(x_n) / T)_c

(the paper's modified cross-entropy L_old with temperature T; lambda_o = 1 and T = 2 are the
paper's values and the defaults here, not tuned on this benchmark yet). Like
:mod:`finetune` it trains on the current task's entries of the shared buffer only
(``train_entries``), so no past task's entry enters its loss; the buffer holds the other
tasks' pairs because every method shares it, but LwF never reads them.

The frozen copy: at :meth:`LwF.before_task` of a visit whose task differs from the previous
visit's, the network as it is then (in the cyclic protocol every visit switches task, so
the copy is the network before this visit's update; in the sequential protocol, before the
task's first episode). Before any task has been trained there is nothing to keep: the first
visit's loss is the cross-entropy alone. The copy is in the checkpoint, so a resumed run is
the uninterrupted one.

Why LwF and not PackNet as the data-free method: PackNet (Mallya and Lazebnik, CVPR 2018)
prunes and freezes a share of the weights per task and needs the task identity at test time
to pick its mask; this benchmark's tests give pi_theta the state only (one head, no task
id), and pruning a 100-100 MLP over five tasks leaves each task a few thousand weights.
LwF needs neither, uses one network like the other methods, and is the data-free baseline
Mammoth and Avalanche ship beside DER++ and GDumb.

Departures: one shared head (the paper adds a head per task; here every task has the same
verbs), and the states distilled are the current task's buffer entries (the paper's are the
new task's training images).
"""
from __future__ import annotations

import copy
import math
from typing import Any

import torch
import torch.nn.functional as F
from tensordict import TensorDict

from llftc_bench.llftc.buffer import ACTION, FEATURES, SharedBuffer
from llftc_bench.methods.base import Method
from llftc_bench.methods.hyperparameters import LwFConfig


def distillation(logits: torch.Tensor, old_logits: torch.Tensor, temperature: float) -> torch.Tensor:
    """Li and Hoiem's L_old: the mean over rows of the cross-entropy of softmax(old / T) against softmax(new / T)."""
    target = F.softmax(old_logits / temperature, dim=1)
    return -(target * F.log_softmax(logits / temperature, dim=1)).sum(dim=1).mean()


class LwF(Method):
    """Current task's entries; CE plus lambda times distillation to the network frozen at the task switch."""

    #: docs/methods.md's methods table (python -m llftc_bench.cli.catalog --write docs/methods.md)
    reference = 'Li and Hoiem, ECCV 2016, "Learning without Forgetting"'
    trains_on = ("the current task's entries only (no past task's data): CE plus `lwf.lambda` times the distillation "
                 "(temperature `lwf.temperature`) to the network as it was when the task began")

    name = "lwf"
    config_section = "lwf"
    config = LwFConfig

    def __init__(self, net: torch.nn.Module, *, lwf_lambda: float = 1.0, temperature: float = 2.0,
                 **base: Any) -> None:
        super().__init__(net, **base)
        for name, value, low in (("lwf_lambda", lwf_lambda, "[0, inf)"), ("temperature", temperature, "(0, inf)")):
            if (isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value)
                    or value < 0 or (name == "temperature" and value == 0)):
                raise ValueError(f"{name}={value!r}: expected a finite number in {low} (Li and Hoiem: "
                                 f"{'1' if name == 'lwf_lambda' else '2'})")
        self.lwf_lambda = float(lwf_lambda)
        self.temperature = float(temperature)
        #: the network frozen at the latest task switch (None before the first switch)
        self.frozen: torch.nn.Module | None = None
        #: the task of the latest visit
        self.previous: int | None = None
        self._penalty: torch.Tensor | None = None

    def _freeze(self) -> torch.nn.Module:
        frozen = copy.deepcopy(self.net)
        for p in frozen.parameters():
            p.requires_grad_(False)
        return frozen.eval()

    def before_task(self, task: int, buffer: SharedBuffer) -> None:
        if self.previous is not None and task != self.previous:
            self.frozen = self._freeze()
        self.previous = task

    def data_loss(self, batch: TensorDict) -> torch.Tensor:
        """CE on the batch; lambda * KD on the same states (the same forward) goes to :meth:`loss_penalty`."""
        if self.frozen is None:
            self._penalty = None
            return self.cross_entropy(batch)
        device = self.params[0].device
        feats, target = batch.get(FEATURES).to(device), batch.get(ACTION).to(device)
        logits = self.net(feats)
        with torch.no_grad():
            old = self.frozen(feats)
        self._penalty = self.lwf_lambda * distillation(logits, old, self.temperature)
        return F.cross_entropy(logits, target)

    def loss_penalty(self, task: int, buffer: SharedBuffer) -> torch.Tensor:
        penalty, self._penalty = self._penalty, None
        return penalty if penalty is not None else super().loss_penalty(task, buffer)

    def extra_state(self) -> dict:
        return {"frozen": None if self.frozen is None else copy.deepcopy(self.frozen.state_dict()),
                "previous": self.previous}

    def load_extra_state(self, state: dict) -> None:
        self.previous = state["previous"]
        self.frozen = None
        if state["frozen"] is not None:
            self.frozen = self._freeze()
            self.frozen.load_state_dict(state["frozen"])
