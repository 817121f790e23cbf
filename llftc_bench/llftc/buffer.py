"""The one shared replay buffer every method reads (paper section 3.4, Table 1).

The robot adds each executed (state, action) pair of an episode, with its optimality cost
B (Eq. 2, LOWER is better), tagged with the task, epoch and episode it came from. At the
end of every episode the trainer calls :meth:`SharedBuffer.shrink`, which keeps
``capacity`` (paper: 300) entries across ALL tasks, chosen by the buffer's selection rule
(:mod:`llftc_bench.llftc.selection`; default ``b``, the paper's: the lowest B, so the task
mix is whatever the ranking leaves, the bias the paper's section 4.1 points out). With
``per_task`` it keeps ``capacity`` entries of EACH task instead (the same rule within each
task), so a later task is not starved by the earlier tasks' pairs. With ``capacity=None``
the buffer is unbounded: :meth:`SharedBuffer.shrink` ejects nothing, every pair offered is
held (the selection rule and ``per_task`` then never act), and the storage grows as pairs
come (doubling). That is the buffer of ``joint``, the multi-task upper reference: every pair
of every task seen so far.

:attr:`SharedBuffer.offered` counts, per task, every pair ever offered to :meth:`extend`;
with the entries held at the end it gives a run's ``buffer_stats`` (kept / offered per task:
whether the memory binds).

Entry keys (one TensorDict row each; the one place they are defined):

============  ===============  =====  ==========================================================
key           shape            dtype  meaning
============  ===============  =====  ==========================================================
``features``  (feature_dim,)   f32    pi_theta's input for the state (``llftc.features``)
``action``    ()               i64    the verb's index in ``sim.vocabulary.Action``
``object``    ()               i64    the object argument (index into the scene's objects), -1
                                      if the verb takes none
``B``         ()               f32    the optimality cost of the pair; lower is better; may be
                                      +inf (an irreversible action that did not complete the goal)
``task``      ()               i64    task id k
``epoch``     ()               i64    epoch in which the pair was gathered
``episode``   ()               i64    episode counter of the run (the trainer's)
``seq``       ()               i64    assigned by the buffer: insertion number, unique over the
                                      buffer's life, never reused (the tie-break uses it)
``logits``    (logits_dim,)    f32    only in a buffer made with ``logits_dim``: pi_theta's
                                      output for the state when the pair was offered (DER++'s
                                      stored logits, ``methods.derpp``); kept with its row
============  ===============  =====  ==========================================================

``logits`` is a key of the storage like the others, so a shrink keeps each kept row's own
logits, :meth:`SharedBuffer.state_dict` carries them and a resumed run reads them back. A
buffer made without ``logits_dim`` (every method but one that sets ``stores_logits``) has no
such key and refuses one, so the other methods neither store nor pay for it.

Ranking and tie-break (deterministic): entries are sorted by ``B`` ascending and, among
equal ``B``, the NEWER entry (larger ``seq``) ranks first, so +inf entries are ejected first
and among equal costs the oldest go first. Why newest-first: B has exact ties at 0 (every
interaction with a reachable object) and +inf; keeping the oldest among ties would let the
first tasks' entries block later tasks' equally good entries forever. NaN costs are rejected
at :meth:`SharedBuffer.extend`.

Why not TorchRL's ``TensorDictMaxValueWriter``: (1) it ranks on insertion with a heap whose
order among equal ranks is an implementation detail, so the tie-break above cannot be
guaranteed; (2) in TorchRL versions without the fix of pytorch/rl#4369 a writer restored
with ``loads`` raises ``TypeError`` on its first write, i.e. a resumed run could not rank at
all; (3) the paper
shrinks once per episode, after the pairs are in, which is what this class does explicitly.
The storage is TorchRL's ``LazyTensorStorage`` under a ``TensorDictReplayBuffer`` with its
default round-robin writer, sized ``capacity + headroom`` so an episode's pairs fit before
the shrink; :meth:`extend` refuses to overflow it instead of letting the round-robin writer
silently overwrite the oldest entries (an unbounded buffer grows its storage instead).
"""
from __future__ import annotations

import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from llftc_bench.llftc.selection import make_selection

FEATURES = "features"
ACTION = "action"
OBJECT = "object"
B_KEY = "B"
TASK = "task"
EPOCH = "epoch"
EPISODE = "episode"
SEQ = "seq"
LOGITS = "logits"

#: the keys a caller passes to :meth:`SharedBuffer.extend`
INPUT_KEYS: tuple[str, ...] = (FEATURES, ACTION, OBJECT, B_KEY, TASK, EPOCH, EPISODE)
#: the keys of every entry read back (INPUT_KEYS plus the buffer's ``seq``)
ENTRY_KEYS: tuple[str, ...] = INPUT_KEYS + (SEQ,)
_INT_KEYS = (ACTION, OBJECT, TASK, EPOCH, EPISODE)
#: key TensorDictReplayBuffer writes into stored rows; not part of an entry
_RB_INDEX = "index"


def _check_int(name: str, value: int, minimum: int, fix: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name}={value!r}: expected an int >= {minimum}; {fix}")
    return value


def validate_pairs(td: TensorDict, feature_dim: int, device: torch.device, logits_dim: int | None = None
                   ) -> TensorDict:
    """The pairs of ``td`` as the buffer stores them (float32 features, B and logits, int64 ids), or a
    ValueError naming the bad key, its shape or dtype and the fix. ``logits`` is required with
    ``logits_dim`` and refused without."""
    if not isinstance(td, TensorDict):
        raise ValueError(f"extend got a {type(td).__name__}: expected a TensorDict with keys {list(INPUT_KEYS)} "
                         "and batch_size [N]; build one with TensorDict({...}, batch_size=[N])")
    if td.batch_dims != 1:
        raise ValueError(f"extend got batch_size {list(td.batch_size)}: expected [N] (one row per pair); "
                         "stack the pairs along dim 0")
    missing = [k for k in INPUT_KEYS if k not in td.keys()]
    if missing:
        raise ValueError(f"extend: missing keys {missing}; expected {list(INPUT_KEYS)} (object=-1 if none)")
    if SEQ in td.keys():
        raise ValueError(f"extend: key {SEQ!r} is assigned by the buffer; remove it from the input")
    if (LOGITS in td.keys()) != (logits_dim is not None):
        raise ValueError(f"extend: key {LOGITS!r} {'given' if LOGITS in td.keys() else 'missing'}, but the buffer was "
                         f"made with logits_dim={logits_dim}; "
                         + ("drop it (only a buffer made with logits_dim stores logits)" if logits_dim is None
                            else f"pass pi_theta's ({td.batch_size[0]}, {logits_dim}) logits of the pairs"))
    n = td.batch_size[0]
    feats = td.get(FEATURES)
    if feats.shape != (n, feature_dim) or not feats.is_floating_point():
        raise ValueError(f"extend: features has shape {tuple(feats.shape)} dtype {feats.dtype}: expected floating "
                         f"({n}, {feature_dim}); build features with the buffer's feature_dim="
                         f"{feature_dim} or make the buffer with feature_dim={feats.shape[-1]}")
    if not torch.isfinite(feats).all():
        raise ValueError(f"extend: features has {int((~torch.isfinite(feats)).any(-1).sum())} row(s) with NaN/inf: "
                         "expected finite values; fix the state abstraction that built them")
    out = {FEATURES: feats.to(torch.float32)}
    for k in _INT_KEYS:
        v = td.get(k)
        if v.shape != (n,) or v.is_floating_point() or v.dtype == torch.bool:
            raise ValueError(f"extend: {k} has shape {tuple(v.shape)} dtype {v.dtype}: expected integer ({n},); "
                             f"pass one integer per pair")
        out[k] = v.to(torch.int64)
    b = td.get(B_KEY)
    if b.shape != (n,) or not b.is_floating_point():
        raise ValueError(f"extend: B has shape {tuple(b.shape)} dtype {b.dtype}: expected floating ({n},)")
    if torch.isnan(b).any():
        raise ValueError(f"extend: B has {int(torch.isnan(b).sum())} NaN value(s): expected a number or +inf; "
                         "fix the optimality function (Eq. 2) for those pairs")
    out[B_KEY] = b.to(torch.float32)
    if logits_dim is not None:
        lg = td.get(LOGITS)
        if lg.shape != (n, logits_dim) or not lg.is_floating_point() or not torch.isfinite(lg).all():
            raise ValueError(f"extend: logits has shape {tuple(lg.shape)} dtype {lg.dtype}: expected finite floating "
                             f"({n}, {logits_dim}), pi_theta's output for each pair's features")
        out[LOGITS] = lg.detach().to(torch.float32)
    if (out[TASK] < 0).any():
        raise ValueError(f"extend: task ids {out[TASK][out[TASK] < 0].tolist()}: expected ids >= 0")
    return TensorDict(out, batch_size=[n], device=device)


class SharedBuffer:
    """Replay buffer of (features, action, object, B, task, epoch, episode) rows, B-ranked.

    Args:
        capacity: entries kept by :meth:`shrink`, across all tasks (paper: 300), or per task
            with ``per_task``; None: unbounded, nothing is ever ejected.
        feature_dim: width of ``features`` (pi_theta's input size).
        headroom: entries that may be added between two shrinks (an episode's
            ``max_actions``, paper: 200). The storage holds ``capacity + headroom``
            (``capacity * num_tasks + headroom`` with ``per_task``; unbounded: it grows).
        device: where the storage lives.
        per_task: keep ``capacity`` entries of each task (task ids ``0 .. num_tasks - 1``).
        num_tasks: the run's number of tasks (sizes the storage with ``per_task``, and counts
            :attr:`offered`).
        selection: the rule :meth:`shrink` keeps entries by, a key of
            :data:`~llftc_bench.llftc.registry.SELECTIONS` (default ``b``, the paper's).
        seed: seeds a random rule (``reservoir``'s tags).
        logits_dim: store a ``logits`` key of this width with every entry (a method with
            ``stores_logits``: DER++); None (default): no logits.
    """

    def __init__(self, capacity: int | None, feature_dim: int, headroom: int = 200,
                 device: torch.device | str = "cpu", per_task: bool = False, num_tasks: int = 1,
                 selection: str = "b", seed: int = 0, logits_dim: int | None = None) -> None:
        self.capacity = None if capacity is None else _check_int(
            "capacity", capacity, 1, "pass the number of entries to keep, e.g. 300 (paper), or None for unbounded")
        self.feature_dim = _check_int("feature_dim", feature_dim, 1, "pass pi_theta's input width, e.g. 3 (paper) or 4")
        self.headroom = _check_int("headroom", headroom, 0,
                                   "pass the most pairs added between shrinks, e.g. max_actions=200")
        self.num_tasks = _check_int("num_tasks", num_tasks, 1, "pass the run's number of tasks")
        self.per_task = bool(per_task)
        self.logits_dim = None if logits_dim is None else _check_int(
            "logits_dim", logits_dim, 1, "pass pi_theta's number of outputs, or None to store no logits")
        #: the keys of every entry read back: ENTRY_KEYS, plus ``logits`` with logits_dim
        self.entry_keys: tuple[str, ...] = ENTRY_KEYS + ((LOGITS,) if self.logits_dim is not None else ())
        self.device = torch.device(device)
        self.selection = make_selection(selection, seed)
        if (self.selection.balanced and not self.per_task and self.capacity is not None
                and self.capacity < self.num_tasks):
            raise ValueError(f"capacity={self.capacity} with selection {selection!r}: a balanced rule gives each of the "
                             f"{self.num_tasks} tasks an equal quota, so the capacity must be at least {self.num_tasks}; "
                             f"raise buffer.capacity or use selection 'b' or 'reservoir'")
        #: the most entries after a shrink (None: unbounded)
        self.kept = None if self.capacity is None else self.capacity * (self.num_tasks if self.per_task else 1)
        #: pairs offered to :meth:`extend`, per task id (0 .. num_tasks - 1), over the buffer's life
        self.offered = [0] * self.num_tasks
        self._size = self.headroom + (self.kept if self.kept is not None else max(self.headroom, 1))
        self._rb = self._storage(self._size)
        self._next_seq = 0

    def _storage(self, size: int) -> TensorDictReplayBuffer:
        return TensorDictReplayBuffer(storage=LazyTensorStorage(size, device=self.device))

    def _fit(self, total: int) -> None:
        """An unbounded buffer's storage, grown (doubling, its entries kept in order) to hold ``total`` entries."""
        if total <= self._size:
            return
        held = self._all() if len(self) else None
        while self._size < total:
            self._size *= 2
        self._rb = self._storage(self._size)
        if held is not None:
            self._rb.extend(held)

    # ------------------------------------------------------------------ writing
    def extend(self, td: TensorDict) -> None:
        """Add a batch of pairs (keys :data:`INPUT_KEYS`, batch_size [N]); assigns ``seq``.

        Raises ValueError on bad keys, shapes, dtypes, NaN B, or if the storage
        (``capacity + headroom``) would overflow before the next :meth:`shrink`.
        """
        rows = validate_pairs(td, self.feature_dim, self.device, self.logits_dim)
        n = rows.batch_size[0]
        if n == 0:
            return
        total = len(self) + n
        if self.kept is None:
            self._fit(total)
        elif total > self.kept + self.headroom:
            raise ValueError(f"extend: {len(self)} + {n} = {total} entries exceed the kept entries + headroom = "
                             f"{self.kept} + {self.headroom}; call shrink() after each episode or make the buffer "
                             f"with headroom >= {total - self.kept}")
        if self.per_task and (rows.get(TASK) >= self.num_tasks).any():
            raise ValueError(f"extend: task ids {sorted(set(rows.get(TASK)[rows.get(TASK) >= self.num_tasks].tolist()))}"
                             f": expected ids below num_tasks={self.num_tasks}; make the buffer with the run's task count")
        ids = rows.get(TASK)
        if (ids >= self.num_tasks).any():
            self.offered += [0] * (int(ids.max()) + 1 - self.num_tasks)
        for t, c in zip(*torch.unique(ids, return_counts=True), strict=True):
            self.offered[int(t)] += int(c)
        rows.set(SEQ, torch.arange(self._next_seq, self._next_seq + n, dtype=torch.int64, device=self.device))
        self._next_seq += n
        self._rb.extend(rows)

    def shrink(self) -> int:
        """Keep ``capacity`` entries (all of them if fewer) of all tasks or (``per_task``) of
        each task, chosen by the selection rule; returns how many were ejected.

        Rule ``b``: B ascending, ties newest (largest ``seq``) first. The kept entries are
        stored back in insertion order, so :meth:`entries` stays in ``seq`` order.
        """
        n = len(self)
        if self.capacity is None or n <= self.capacity:
            return 0
        td = self._all()
        seq = td.get(SEQ)
        keep = self.selection.keep(td.get(B_KEY).double(), td.get(TASK), seq, self.capacity, self.per_task)
        if keep.numel() == n:
            return 0
        keep = keep[torch.argsort(seq[keep])]
        kept = td[keep].clone()
        self._rb.empty()
        self._rb.extend(kept)
        return n - int(keep.numel())

    # ------------------------------------------------------------------ reading
    def __len__(self) -> int:
        return len(self._rb)

    def _all(self) -> TensorDict:
        n = len(self)
        if n == 0:
            return self._empty_entries()
        td = self._rb.storage.get(torch.arange(n))
        return td.select(*self.entry_keys).clone()

    def _empty_entries(self) -> TensorDict:
        src = {FEATURES: torch.zeros(0, self.feature_dim, dtype=torch.float32), B_KEY: torch.zeros(0)}
        src.update({k: torch.zeros(0, dtype=torch.int64) for k in _INT_KEYS + (SEQ,)})
        if self.logits_dim is not None:
            src[LOGITS] = torch.zeros(0, self.logits_dim, dtype=torch.float32)
        return TensorDict(src, batch_size=[0], device=self.device)

    def entries(self, tasks: int | list[int] | tuple[int, ...] | set[int] | None = None) -> TensorDict:
        """A copy of the entries (keys :attr:`entry_keys`) in ``seq`` order; of all tasks, or those in ``tasks``."""
        td = self._all()
        if tasks is None:
            return td
        ids = [tasks] if isinstance(tasks, int) else list(tasks)
        mask = torch.isin(td.get(TASK), torch.tensor(ids, dtype=torch.int64, device=self.device))
        return td[mask]

    def tasks_present(self) -> list[int]:
        """Sorted task ids with at least one entry."""
        return sorted(set(self._all().get(TASK).tolist()))

    def kept_per_task(self) -> list[int]:
        """Entries held now, per task id (0 .. num_tasks - 1, as :attr:`offered`)."""
        return torch.bincount(self._all().get(TASK), minlength=len(self.offered)).tolist()

    def stats(self) -> dict[str, list[int]]:
        """``{"offered": [...], "kept": [...]}`` per task id: pairs offered over the buffer's life, entries held now."""
        return {"offered": list(self.offered), "kept": self.kept_per_task()}

    # ------------------------------------------------------------------ checkpoint
    def state_dict(self) -> dict:
        """Plain tensors and ints (loads with ``torch.load(weights_only=True)``)."""
        td = self._all()
        return {"capacity": self.capacity, "feature_dim": self.feature_dim, "headroom": self.headroom,
                "per_task": self.per_task, "num_tasks": self.num_tasks, "selection": self.selection.name,
                "next_seq": self._next_seq, "offered": list(self.offered), "logits_dim": self.logits_dim,
                "entries": {k: td.get(k).cpu() for k in self.entry_keys}}

    def load_state_dict(self, state: dict) -> None:
        """Replace the contents with a :meth:`state_dict`; the shape arguments must match."""
        defaults = {"per_task": False, "num_tasks": self.num_tasks, "selection": "b", "logits_dim": None}  # older checkpoints
        ours = {"selection": self.selection.name}
        for name in ("capacity", "feature_dim", "headroom", "per_task", "num_tasks", "selection", "logits_dim"):
            if state.get(name, defaults.get(name)) != ours.get(name, getattr(self, name, None)):
                raise ValueError(f"load_state_dict: checkpoint {name}={state.get(name, defaults.get(name))} but this "
                                 f"buffer has {name}={ours.get(name, getattr(self, name, None))}; make the buffer with "
                                 f"{name}={state.get(name, defaults.get(name))}")
        ent = state["entries"]
        n = int(ent[SEQ].shape[0])
        td = TensorDict({k: ent[k].to(self.device) for k in self.entry_keys}, batch_size=[n], device=self.device)
        self._rb.empty()
        if n:
            if self.kept is None:
                self._fit(n)
            self._rb.extend(td)
        self._next_seq = int(state["next_seq"])
        self.offered = [int(c) for c in state.get("offered", [0] * self.num_tasks)]

    def __repr__(self) -> str:
        cap = "unbounded" if self.capacity is None else f"{self.capacity}{' per task' if self.per_task else ''}"
        return (f"SharedBuffer(len={len(self)}, capacity={cap}, "
                f"selection={self.selection.name}, "
                f"feature_dim={self.feature_dim}, "
                f"headroom={self.headroom}, tasks={self.tasks_present()})")
