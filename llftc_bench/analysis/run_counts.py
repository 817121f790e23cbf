"""How many runs a leaderboard row launched, finished and lost (diverged, unfinished or missing).

A row (one ``(method, protocol, config_hash, git_commit)`` group) averages its finished runs
only. The counts say what stands behind that mean:

- ``launched``: the row's result files found under the runs folders, whatever their
  ``status`` (``finished``; ``diverged``: the run stopped because its training loss went
  non-finite or past its bound, file and checkpoint kept; anything else, e.g. ``running``:
  stopped part-way);
- ``finished`` and ``diverged``: of those, by ``status``;
- ``missing``: runs of the row's grid with no result file at all. A sweep runs every method
  on one grid of seeds and task orders, so the grid of a row is the union of the (seed, task
  order) pairs of every result file of its pairing (the rows of the same protocol, commit and
  config but the method, :data:`UNPAIRED_KEYS`); a pair that another method of the pairing has
  and this row lacks is missing. A run missing from every method of a pairing cannot be known
  from the files (``python -m llftc_bench.compare <sweep> --dry-run`` lists the grid).

A row is complete when every run of its grid finished. The leaderboard keeps an incomplete row
in its tables, says so in its ``runs`` cell (``8 of 10 (1 diverged, 1 missing)``), and does not
rank it among the complete rows: it is sorted after them (:mod:`llftc_bench.analysis.leaderboard_rows`).
A run that diverged or never ran is not a random loss: it is where the method failed or cost
most, so the mean of the runs left is biased in the method's favour, and a rank against rows
measured on the whole grid would not compare like with like.
"""
from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

from llftc_bench.protocol.results import DIVERGED, RunResults

#: config keys that do not keep two rows from pairing (the method, and what does not change the numbers)
UNPAIRED_KEYS = frozenset({"method", "run_name", "seed", "output", "wandb", "checkpoint_every", "video", "resume",
                           "overwrite"})


@dataclass(frozen=True)
class RunCounts:
    """A row's runs: result files found (``launched``), of them ``finished`` and ``diverged``, and
    the runs of its grid without a file (``missing``)."""

    launched: int
    finished: int
    diverged: int = 0
    missing: int = 0

    @property
    def unfinished(self) -> int:
        """Files neither finished nor diverged (a run stopped part-way)."""
        return self.launched - self.finished - self.diverged

    @property
    def planned(self) -> int:
        return self.launched + self.missing

    @property
    def complete(self) -> bool:
        return self.finished == self.planned

    def label(self) -> str:
        """``10`` for a complete row, else e.g. ``8 of 10 (1 diverged, 1 missing)``."""
        if self.complete:
            return str(self.finished)
        parts = [f"{n} {what}" for n, what in ((self.diverged, "diverged"), (self.unfinished, "unfinished"),
                                               (self.missing, "missing")) if n]
        return f"{self.finished} of {self.planned} ({', '.join(parts)})"


def group_key(res: RunResults) -> tuple[str, str, str, str]:
    m = res.meta
    return (m.method, m.protocol, m.config_hash, m.git_commit or "unknown")


def order_key(res: RunResults) -> str:
    return json.dumps(res.meta.slots())


def run_key(res: RunResults) -> tuple[int, str]:
    return (res.meta.seed, order_key(res))


def pairing_of(res: RunResults) -> str:
    """The rows a run's row pairs with: its protocol, commit and config but the method (and the keys
    of :data:`UNPAIRED_KEYS`), its scenes and tasks as sets (a row holds every task order)."""
    config = {k: v for k, v in res.meta.config.items() if k not in UNPAIRED_KEYS}
    config["scenes"] = sorted(map(str, config.get("scenes") or []))
    config["tasks"] = sorted(map(str, config.get("tasks") or []))
    return json.dumps([res.meta.protocol, res.meta.git_commit or "unknown", config], sort_keys=True)


def count(every: Sequence[RunResults]) -> dict[tuple[str, str, str, str], RunCounts]:
    """The :class:`RunCounts` of every group of ``every`` (result files of any status)."""
    groups: dict[tuple, list[RunResults]] = {}
    grids: dict[str, set] = {}
    for r in every:
        groups.setdefault(group_key(r), []).append(r)
        grids.setdefault(pairing_of(r), set()).add(run_key(r))
    out = {}
    for key, members in groups.items():
        have = {run_key(r) for r in members}
        grid = grids[pairing_of(members[0])]
        out[key] = RunCounts(launched=len(members), finished=sum(r.finished for r in members),
                             diverged=sum(r.status == DIVERGED for r in members), missing=len(grid - have))
    return out


def unranked_lines(every: Sequence[RunResults]) -> list[str]:
    """One line per group of ``every`` without a finished run (no row of the tables: nothing to average)."""
    lines = []
    for (method, protocol, chash, commit), c in sorted(count(every).items()):
        if c.finished == 0:
            lines.append(f"- {method} / {protocol} / {chash} / {commit[:10]}: {c.label()}; no finished run, so no "
                         "row")
    return lines


__all__ = ["DIVERGED", "RunCounts", "UNPAIRED_KEYS", "count", "group_key", "order_key", "pairing_of", "run_key",
           "unranked_lines"]
