"""What a run tests and whether it learns: the table from a CLI method name to a test plan.

A ``--method`` name is either a learning rule (a name in
:data:`llftc_bench.methods.METHODS`: it trains pi_theta and is tested with pi_theta alone,
the primary subject, in every row, and with the LLfTC lookahead (Eq. 4) and pi alone
where the paper's Table 2 needs them: row 0 and the last row) or one of the :data:`BASELINES`, which have no
learning rule: ``pi_only`` tests pi alone (the paper's RRT column of Table 2, section 4.2)
and ``random`` tests uniformly random valid actions (the customary chance floor). A run
without a learning rule has no training episodes: its schedule is row 0 only.

:data:`FIXED_POLICIES` are the test policies nothing learned can change (pi and random):
the schedule tests them in row 0 only and the matrices repeat that row in every row.

:data:`UNBOUNDED_BUFFER` are the learning rules whose run keeps every pair offered: their
shared buffer is unbounded (``buffer.capacity`` null) in every suite, whatever the preset
says (:func:`llftc_bench.config.parse_cli` sets it; a bounded one is refused).
"""
from __future__ import annotations

from dataclasses import dataclass

from llftc_bench.protocol.policies import TEST_POLICIES

#: test policies that nothing learned changes: tested once (row 0), repeated in every row
FIXED_POLICIES = frozenset({"pi", "random"})


@dataclass(frozen=True)
class TestPlan:
    """Whether a run learns, and the policies its test rows use (the first is the main one:
    ``matrices`` and ``metrics`` of the result file, the videos)."""

    __test__ = False  # not a pytest class

    learns: bool
    policies: tuple[str, ...]

    def __post_init__(self) -> None:
        unknown = [p for p in self.policies if p not in TEST_POLICIES]
        if not self.policies or unknown:
            raise ValueError(f"TestPlan policies {list(self.policies)}: expected one or more of {list(TEST_POLICIES)}")

    @property
    def main(self) -> str:
        return self.policies[0]


#: learning rules that train on every pair of every task seen so far: their buffer is unbounded by
#: definition (joint, the multi-task upper reference), so a preset's ``buffer.capacity`` does not apply
UNBOUNDED_BUFFER = frozenset({"joint"})

#: the plan of every learning rule
LEARNING = TestPlan(learns=True, policies=("pi_theta", "llftc", "pi"))
#: the CLI method names without a learning rule, and what they test
BASELINES: dict[str, TestPlan] = {
    "pi_only": TestPlan(learns=False, policies=("pi",)),
    "random": TestPlan(learns=False, policies=("random",)),
}


def plan_for(method: str) -> TestPlan:
    """The test plan of CLI method name ``method`` (a baseline's, else :data:`LEARNING`)."""
    return BASELINES.get(method, LEARNING)


def method_names() -> list[str]:
    """Every ``--method`` name: the learning rules in registry order, then the baselines."""
    from llftc_bench.methods import METHODS

    return [*METHODS, *(b for b in BASELINES if b not in METHODS)]
