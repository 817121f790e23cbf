"""Which entries the shared buffer keeps when it shrinks: the selection rules, one class each.

A rule sees every entry the buffer holds after an episode's pairs were added (B, task and
``seq``, the insertion number) and returns the indices of those to keep, at most
``capacity``. With the buffer's ``per_task`` the rule is applied to each task's entries on
their own, ``capacity`` each; otherwise ``capacity`` is the budget over all tasks.

==============  ==================================================================================
rule            keeps
==============  ==================================================================================
``b``           the ``capacity`` lowest-B entries over all tasks (LLfTC, section 3.4: "the 300
                data points with the lowest B"); the task mix is whatever the ranking leaves
``b_balanced``  the same B ranking within equal per-task quotas of ``capacity`` over the tasks
                present (:func:`stratified_sizes`), so a later task is not squeezed out by the
                earlier tasks' cheaper pairs
``reservoir``   a uniform random subset of every pair ever offered (reservoir sampling; Chaudhry
                et al. 2019, "On Tiny Episodic Memories in Continual Learning", section 4)
``ring``        the most recent pairs of each task, in equal quotas (the per-task ring buffers of
                the GEM reference code, Lopez-Paz and Ranzato 2017)
==============  ==================================================================================

Quotas (``b_balanced``, ``ring``): the budget is split as evenly as possible over the tasks
present; a task holding fewer entries than its share keeps all of them and the rest goes to
the others; earlier task ids take the remainder of an uneven split. The quota follows the
tasks seen so far, so the first task of a sequence may use the whole budget until a second
one arrives (the GEM reference fixes ``capacity / T`` per task from the start; here the
current task's entries are also its training data, and a fixed quota would starve it).

Reservoir as bottom-k: each pair gets a tag uniform in [0, 1) at insertion and the buffer
keeps the ``capacity`` smallest tags. The kept set is a uniform random ``capacity``-subset
of the stream, the distribution Vitter's Algorithm R gives (Efraimidis and Spirakis 2006,
weighted random sampling with a reservoir, with unit weights). The tag is a hash of
(seed, ``seq``) (SplitMix64), so it needs no state of its own: a resumed buffer computes
the same tags, and a pair's fate does not depend on when the buffer shrinks.

Ties are broken deterministically by ``seq``: ``b`` and ``b_balanced`` keep the NEWER of two
equal-B entries (the reason is in :mod:`llftc_bench.llftc.buffer`), ``ring`` keeps the newest
by definition, ``reservoir`` tags are distinct with probability 1 - 2^-53 per pair and fall
back to the newer ``seq``.
"""
from __future__ import annotations

from typing import ClassVar

import numpy as np
import torch

from llftc_bench.llftc.registry import SELECTIONS


def stratified_sizes(counts: list[int], total: int) -> list[int]:
    """``total`` split as evenly as possible over groups of ``counts`` entries (water-filling).

    A group with fewer entries than its share gives all of them and the rest goes to the
    others; earlier groups take the remainder of an uneven split. E.g. counts [1, 9],
    total 4 -> [1, 3]; [5, 5, 5], 4 -> [2, 1, 1].
    """
    sizes = [0] * len(counts)
    left = min(total, sum(counts))
    while left > 0:
        open_ = [k for k in range(len(counts)) if sizes[k] < counts[k]]
        share, extra = divmod(left, len(open_))
        for i, k in enumerate(open_):
            take = min(counts[k] - sizes[k], share + (1 if i < extra else 0))
            sizes[k] += take
            left -= take
    return sizes


def _by_b(idx: torch.Tensor, b: torch.Tensor, seq: torch.Tensor, k: int) -> torch.Tensor:
    """The ``k`` best of ``idx``: B ascending, ties newest (largest ``seq``) first."""
    order = idx[torch.argsort(-seq[idx], stable=True)]       # lexicographic: -seq, then a STABLE sort by B
    return order[torch.argsort(b[order], stable=True)][:k]


def _groups(everything: torch.Tensor, task: torch.Tensor) -> list[torch.Tensor]:
    """The indices of each task's entries, ascending task ids."""
    return [everything[task == t] for t in torch.unique(task)]


def _newest(idx: torch.Tensor, seq: torch.Tensor, k: int) -> torch.Tensor:
    return idx[torch.argsort(-seq[idx], stable=True)][:k]


_MASK64 = np.uint64(0xFFFFFFFFFFFFFFFF)


def reservoir_tags(seq: torch.Tensor, seed: int) -> torch.Tensor:
    """Each ``seq``'s tag, uniform in [0, 1) (float64): SplitMix64 of ``seed * 2^32 + seq``'s golden-ratio step."""
    with np.errstate(over="ignore"):
        z = (np.asarray(seq.cpu().numpy(), dtype=np.uint64) + np.uint64(seed % 2**32) * np.uint64(2**32) + np.uint64(1)) \
            * np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = (z ^ (z >> np.uint64(31))) & _MASK64
    return torch.from_numpy((z >> np.uint64(11)).astype(np.float64) / float(2**53)).to(seq.device)


class Selection:
    """A selection rule: :meth:`keep` returns the indices of the entries to keep."""

    name: ClassVar[str] = ""
    #: the rule splits a shared budget into per-task quotas (needs capacity >= number of tasks)
    balanced: ClassVar[bool] = False

    def __init__(self, seed: int = 0) -> None:
        self.seed = int(seed)

    def keep(self, b: torch.Tensor, task: torch.Tensor, seq: torch.Tensor, capacity: int,
             per_task: bool) -> torch.Tensor:
        """Indices into the entries (any order) of at most ``capacity`` (per task with ``per_task``) to keep."""
        everything = torch.arange(b.shape[0], device=seq.device)
        if per_task:
            return torch.cat([self.best(g, b, seq, capacity) for g in _groups(everything, task)])
        return self.shared(everything, task, b, seq, capacity)

    def best(self, idx: torch.Tensor, b: torch.Tensor, seq: torch.Tensor, k: int) -> torch.Tensor:
        """The ``k`` entries of ``idx`` the rule prefers."""
        raise NotImplementedError

    def shared(self, everything: torch.Tensor, task: torch.Tensor, b: torch.Tensor, seq: torch.Tensor,
               capacity: int) -> torch.Tensor:
        """A budget over all tasks. Default: equal quotas over the tasks present, :meth:`best` within each."""
        groups = _groups(everything, task)
        sizes = stratified_sizes([len(g) for g in groups], capacity)
        return torch.cat([self.best(g, b, seq, s) for g, s in zip(groups, sizes, strict=True)])


class BRanked(Selection):
    """``b``: the lowest B over all tasks (the paper's rule, section 3.4)."""

    name = "b"

    def best(self, idx, b, seq, k):
        return _by_b(idx, b, seq, k)

    def shared(self, everything, task, b, seq, capacity):
        return _by_b(everything, b, seq, capacity)


class BBalanced(Selection):
    """``b_balanced``: the lowest B of each task within equal per-task quotas."""

    name = "b_balanced"
    balanced = True

    def best(self, idx, b, seq, k):
        return _by_b(idx, b, seq, k)


class Reservoir(Selection):
    """``reservoir``: a uniform sample of the stream of offered pairs (bottom-k of hashed tags)."""

    name = "reservoir"

    def best(self, idx, b, seq, k):
        order = idx[torch.argsort(-seq[idx], stable=True)]
        tags = reservoir_tags(seq[order], self.seed)
        return order[torch.argsort(tags, stable=True)][:k]

    def shared(self, everything, task, b, seq, capacity):
        return self.best(everything, b, seq, capacity)


class Ring(Selection):
    """``ring``: the most recent pairs of each task, in equal quotas (GEM's reference code)."""

    name = "ring"
    balanced = True

    def best(self, idx, b, seq, k):
        return _newest(idx, seq, k)


def make_selection(name: str, seed: int = 0) -> Selection:
    """The rule ``name`` (a key of :data:`SELECTIONS`); ValueError names the rules otherwise."""
    if name not in SELECTIONS:
        raise ValueError(f"buffer.selection={name!r}: expected one of {list(SELECTIONS)}; "
                         "b is the paper's rule (lowest B over all tasks)")
    return SELECTIONS[name](seed)
