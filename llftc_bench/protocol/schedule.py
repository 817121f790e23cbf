"""The run's steps in order (paper section 3.4): train and test steps, and test-row identities.

A run is a fixed list of *steps*, each one episode, worked off in order:

- :class:`TrainStep` (task k, epoch e): pi explores task k; ``first``/``last`` mark the
  first and last episode of a task visit (``method.before_task`` / ``after_task``).
- :class:`TestStep` (row, task j, policy p, i): test episode i of policy p on task j,
  filling ``row`` of the matrices.

A :class:`TestRow` is when a row is tested: before any training, after task k of pass e
(pass 0 is the first; in the sequential protocol "after task k" is after all its
epochs), or after all training (``final``: the cyclic protocol with epochs > 1, no
``every_cycle`` and no ``pass_rows``). Its :attr:`TestRow.key` is the string the result file uses: ``"0"``,
``"k"`` (first pass), ``"c<e>.<k>"`` (pass e > 0), ``"final"``.

Protocols (:class:`TaskProtocol`): ``cyclic`` (the paper: each of ``epochs`` passes visits
every task in order, one episode per visit) and ``sequential`` (all epochs of task k, then
task k+1). A :class:`~enum.StrEnum`, so that code compares against a member rather than a
spelled-out string, while a config, a result file and the config hash keep the plain
string: a member equals its value and JSON writes it as the value.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum

from llftc_bench.protocol.plan import FIXED_POLICIES, TestPlan


class TaskProtocol(StrEnum):
    """The order of training episodes over the task sequence (the config's ``protocol``)."""

    CYCLIC = "cyclic"  # the paper: each epoch visits every task
    SEQUENTIAL = "sequential"  # classic continual learning: all epochs of a task, then the next


#: every protocol name, as plain strings (the config's choices and the error messages)
PROTOCOLS: tuple[str, ...] = tuple(p.value for p in TaskProtocol)
#: where the plan's learned policies other than the main one are tested: row 0 and the last row, or every row
SIDE_ROWS = ("ends", "every", "none")


@dataclass(frozen=True)
class TestRow:
    """A test row: after ``after`` tasks of pass ``pass_`` (``after`` = 0: before training),
    or ``final`` (after all training)."""

    __test__ = False  # not a pytest class

    after: int = 0
    pass_: int = 0
    final: bool = False

    @classmethod
    def before_training(cls) -> TestRow:
        return cls()

    @classmethod
    def after_all_training(cls) -> TestRow:
        return cls(final=True)

    @property
    def key(self) -> str:
        """The row's name in the result file: ``0``..``T``, ``c<e>.<k>`` or ``final``."""
        if self.final:
            return "final"
        return str(self.after) if self.pass_ == 0 else f"c{self.pass_}.{self.after}"

    @property
    def first_pass(self) -> bool:
        """Row 0..T of the matrices R and A (before training or after a task of pass 0)."""
        return not self.final and self.pass_ == 0

    @classmethod
    def from_key(cls, key: str | int) -> TestRow:
        """Inverse of :attr:`key`; ValueError naming the key otherwise."""
        text = str(key)
        if text == "final":
            return cls(final=True)
        if text.isdigit():
            return cls(after=int(text))
        m = re.fullmatch(r"c(\d+)\.(\d+)", text)
        if m is None:
            raise ValueError(f"test row {key!r}: expected '0'..'T', 'c<pass>.<task>' or 'final'")
        return cls(after=int(m[2]), pass_=int(m[1]))

    def label(self, scenes: list[str]) -> str:
        """How tables name the row: "before training", "after <scene>", "epoch <e+1>
        after <scene>", "after all training" (``scenes``: the task order, unique names)."""
        if self.final:
            return "after all training"
        if self.after == 0:
            return "before training"
        if self.pass_ == 0:
            return f"after {scenes[self.after - 1]}"
        return f"epoch {self.pass_ + 1} after {scenes[self.after - 1]}"


@dataclass(frozen=True)
class TrainStep:
    """One training episode of task ``task`` in epoch ``epoch``."""

    task: int
    epoch: int
    first: bool  # the first episode of the task visit
    last: bool  # the last episode of the task visit


@dataclass(frozen=True)
class TestStep:
    """Test episode ``i`` of ``policy`` on task ``task``, for ``row``."""

    __test__ = False  # not a pytest class

    row: TestRow
    task: int
    policy: str
    i: int


Step = TrainStep | TestStep


def build_schedule(n_tasks: int, protocol: str, epochs: int, plan: TestPlan, test_episodes: int,
                   every_cycle: bool, pass_rows: bool = True, side_rows: str = "ends") -> list[Step]:
    """The run's steps in order (see the module docstring).

    Rows of the cyclic protocol after the first pass: every task of every pass
    (``every_cycle``), else with ``pass_rows`` the row after each pass (``c<e>.T``: the
    continual-evaluation curve) and every task of the last pass (so the summary metrics
    come from the last pass), else ``final`` only. The main policy (``plan.main``) is
    tested in every row; the plan's other learned policies (the LLfTC combined test) in
    row 0 and the last row only (``side_rows="ends"``), in every row (``"every"``) or not at
    all (``"none"``: pi_theta alone, for suites that measure only the learned policy); a
    policy of :data:`~llftc_bench.protocol.plan.FIXED_POLICIES` in row 0 only (not with
    ``"none"``, unless it is the plan's main policy). A plan that does not learn has row 0 only.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol={protocol!r}: expected one of {list(PROTOCOLS)}")
    if side_rows not in SIDE_ROWS:
        raise ValueError(f"side_rows={side_rows!r}: expected one of {list(SIDE_ROWS)}")
    order: list[TrainStep | TestRow] = [TestRow.before_training()]
    if plan.learns and protocol == TaskProtocol.CYCLIC:
        for e in range(epochs):
            for k in range(n_tasks):
                order.append(TrainStep(k, e, first=True, last=True))
                last_pass = e == epochs - 1
                if e == 0:
                    order.append(TestRow(after=k + 1))
                elif every_cycle or (pass_rows and (k == n_tasks - 1 or last_pass)):
                    order.append(TestRow(after=k + 1, pass_=e))
        if epochs > 1 and not every_cycle and not pass_rows:
            order.append(TestRow.after_all_training())
    elif plan.learns:
        for k in range(n_tasks):
            for e in range(epochs):
                order.append(TrainStep(k, e, first=e == 0, last=e == epochs - 1))
            order.append(TestRow(after=k + 1))
    rows = [r for r in order if isinstance(r, TestRow)]
    ends = {rows[0], rows[-1]}
    steps: list[Step] = []
    for item in order:
        if isinstance(item, TrainStep):
            steps.append(item)
            continue
        for j in range(n_tasks):
            for p in plan.policies:
                if p in FIXED_POLICIES and item != TestRow.before_training():
                    continue  # not learned: tested once, repeated in every row
                if p != plan.main and (side_rows == "none" or (side_rows == "ends" and item not in ends)):
                    continue
                for i in range(test_episodes):
                    steps.append(TestStep(item, j, p, i))
    return steps


def tested_rows(schedule: list[Step]) -> list[TestRow]:
    """The rows the schedule tests, in the order it first tests them."""
    rows: list[TestRow] = []
    for s in schedule:
        if isinstance(s, TestStep) and s.row not in rows:
            rows.append(s.row)
    return rows

