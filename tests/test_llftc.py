"""The paper's pieces (llftc_bench.llftc): diff, B, features, pi_theta, pi.

Every number below is worked out by hand in the comments; states are small hand-built
TensorDicts (no simulator).
"""
from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict

from llftc_bench.envs import state as S
from llftc_bench.envs.vocabulary import NUM_ACTIONS, Action
from llftc_bench.llftc.diff import diff
from llftc_bench.llftc.features import FEATURE_SETS, feature_dim, features
from llftc_bench.llftc.optimality import MIN_GOAL_DISTANCE, goal_state, optimality
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.tasks import Status, SubGoal

NAMES = ("apple", "cup", "bowl", "table")
APPLE, CUP, BOWL, TABLE = range(4)
PICK_APPLE = SubGoal("apple", Status.PickUp)
PUT_APPLE = SubGoal("apple", Status.Put, "table")


def make_state(agent=(0.0, 0.0, 1.0), heading=0.0, tilt=0.0, visible=(), reachable=(), held=(),
               object_pos=None) -> TensorDict:
    n = len(NAMES)

    def flags(idx):
        f = torch.zeros(n, dtype=torch.bool)
        f[list(idx)] = True
        return f

    if object_pos is None:
        object_pos = [[3.0, 4.0, 1.0], [1.0, 1.0, 0.5], [-2.0, 0.0, 0.5], [5.0, 5.0, 0.7]]
    return TensorDict({
        S.AGENT_POS: torch.tensor(agent, dtype=torch.float32),
        S.HEADING: torch.tensor([heading], dtype=torch.float32),
        S.HEAD_TILT: torch.tensor([tilt], dtype=torch.float32),
        S.VISIBLE: flags(visible), S.REACHABLE: flags(reachable),
        S.OBJECT_POS: torch.tensor(object_pos, dtype=torch.float32),
        S.HELD: flags(held), S.IS_OPEN: flags(()), S.IS_ON: flags(()),
    }, batch_size=[])


# ---------------------------------------------------------------- diff (Eq. 1)

def test_diff_of_a_state_with_itself_is_zero():
    s = make_state(agent=(1.0, 2.0, 1.0), visible=(APPLE, CUP))
    # Eq. 1 as printed (|V1|+|V2|-|V1 u V2| = intersection = 2) would give 10 * 2 = 20 here
    assert diff(s, s) == 0.0


def test_diff_worked_example_two_common_one_differing():
    pos1 = [[1.0, 1.0, 0.5], [2.0, 0.0, 0.5], [0.0, 3.0, 0.5], [5.0, 5.0, 0.7]]
    pos2 = [[1.0, 1.0, 0.5], [2.3, 0.4, 0.5], [100.0, 3.0, 0.5], [5.0, 5.0, 0.7]]
    s1 = make_state(agent=(0.0, 0.0, 1.0), visible=(APPLE, CUP, BOWL), object_pos=pos1)
    s2 = make_state(agent=(3.0, 4.0, 1.0), visible=(APPLE, CUP), object_pos=pos2)
    # agent: |(3, 4, 0)| = 5
    # visible: V1 = {apple, cup, bowl}, V2 = {apple, cup}; symmetric difference {bowl} -> 10 * 1 = 10
    # common objects: apple unmoved -> 0; cup moved by (0.3, 0.4, 0) -> 0.5
    # bowl moved by 100 but is seen only in s1 -> not in the sum
    # diff = 5 + 10 + 0.5 = 15.5   (Eq. 1 as printed: 5 + 10 * 2 + ... = 25.5 or more)
    assert diff(s1, s2) == pytest.approx(15.5, abs=1e-5)
    assert diff(s2, s1) == pytest.approx(15.5, abs=1e-5)


def test_diff_is_symmetric_and_non_negative_on_random_states():
    g = torch.Generator().manual_seed(0)
    for _ in range(50):
        a, b = (make_state(agent=tuple(torch.randn(3, generator=g).tolist()),
                           visible=tuple(torch.nonzero(torch.rand(4, generator=g) < 0.5).flatten().tolist()),
                           object_pos=torch.randn(4, 3, generator=g).tolist()) for _ in range(2))
        assert diff(a, b) == pytest.approx(diff(b, a), abs=1e-9)
        assert diff(a, b) >= 0.0
        assert diff(a, a) == 0.0


def test_diff_rejects_states_of_different_scenes():
    s = make_state()
    other = s.clone()
    other[S.VISIBLE] = torch.zeros(3, dtype=torch.bool)
    with pytest.raises(ValueError, match="same scene"):
        diff(s, other)


# ---------------------------------------------------------------- goal state and B (Eq. 2)

def test_goal_state_is_agent_at_target_seeing_only_it():
    s = make_state(agent=(0.0, 0.0, 1.0), visible=(CUP,), reachable=(CUP,))
    g = goal_state(s, PICK_APPLE, NAMES)
    assert g[S.AGENT_POS].tolist() == [3.0, 4.0, 1.0]          # the apple's position
    assert g[S.VISIBLE].tolist() == [True, False, False, False]
    assert g[S.REACHABLE].tolist() == [True, False, False, False]
    assert s[S.AGENT_POS].tolist() == [0.0, 0.0, 1.0]           # input untouched
    # Put: the target is the receptacle
    gp = goal_state(s, PUT_APPLE, NAMES)
    assert gp[S.AGENT_POS].tolist() == pytest.approx([5.0, 5.0, 0.7])
    assert gp[S.VISIBLE].tolist() == [False, False, False, True]


# Apple at (3, 4, 1), agent at (0, 0, 1): distance 5; apple not visible.
# diff(s, goal) = 5 (position) + 10 * |{} sym-diff {apple}| = 5 + 10 = 15.

def test_B_of_a_move_toward_the_goal_is_negative():
    s = make_state(agent=(0.0, 0.0, 1.0))
    s2 = make_state(agent=(0.6, 0.8, 1.0))  # one metre toward the apple: 4 m left
    # diff(s', goal) = 4 + 10 = 14; B = (14 - 15) / 5 = -0.2   (Eq. 2 as printed: +0.2)
    b = optimality(s, Action.MoveAhead, s2, PICK_APPLE, NAMES, completes_goal=False)
    assert b == pytest.approx(-0.2, abs=1e-6)


def test_B_of_a_move_away_from_the_goal_is_positive():
    s = make_state(agent=(0.0, 0.0, 1.0))
    s2 = make_state(agent=(-0.6, -0.8, 1.0))  # one metre away: 6 m to go
    # diff(s', goal) = 6 + 10 = 16; B = (16 - 15) / 5 = +0.2
    b = optimality(s, Action.MoveBack, s2, PICK_APPLE, NAMES, completes_goal=False)
    assert b == pytest.approx(0.2, abs=1e-6)


def test_B_counts_what_comes_into_view():
    s = make_state(agent=(0.0, 0.0, 1.0))
    # rotate in place and see the apple: diff(s', goal) = 5 + 0 + |apple - apple| = 5; B = (5 - 15) / 5 = -2
    seen = make_state(agent=(0.0, 0.0, 1.0), heading=0.9, visible=(APPLE,))
    assert optimality(s, Action.RotateLeft, seen, PICK_APPLE, NAMES, completes_goal=False) == pytest.approx(-2.0)
    # rotate and see the cup instead: diff(s', goal) = 5 + 10 * |{cup, apple}| = 25; B = (25 - 15) / 5 = +2
    cup = make_state(agent=(0.0, 0.0, 1.0), heading=0.9, visible=(CUP,))
    assert optimality(s, Action.RotateLeft, cup, PICK_APPLE, NAMES, completes_goal=False) == pytest.approx(2.0)


def test_B_guards_a_zero_distance_to_the_goal_object():
    s = make_state(agent=(3.0, 4.0, 1.0))           # at the apple's reference point
    s2 = make_state(agent=(3.0, 4.0, 1.0), visible=(APPLE,))  # LookDown: the apple comes into view
    # diff(s, goal) = 0 + 10 = 10, diff(s', goal) = 0; B = (0 - 10) / MIN_GOAL_DISTANCE (0.1) = -100
    b = optimality(s, Action.LookDown, s2, PICK_APPLE, NAMES, completes_goal=False)
    assert b == pytest.approx(-10.0 / MIN_GOAL_DISTANCE)
    assert math.isfinite(b)


def test_B_of_interactions():
    s = make_state(visible=(APPLE, CUP), reachable=(APPLE,))
    s2 = make_state(visible=(APPLE, CUP), reachable=(APPLE,), held=(APPLE,))
    assert optimality(s, Action.PickupObject, s2, PICK_APPLE, NAMES, completes_goal=True, obj_index=APPLE) == 0.0
    # a reachable non-goal interaction is also 0 (Eq. 2 "obj in Reachable Objects")
    assert optimality(s, Action.OpenObject, s, PICK_APPLE, NAMES, completes_goal=False, obj_index=APPLE) == 0.0
    # cup is visible but not reachable: +inf (our choice)
    assert optimality(s, Action.PickupObject, s, PICK_APPLE, NAMES, completes_goal=False, obj_index=CUP) == math.inf
    with pytest.raises(ValueError, match="obj_index"):
        optimality(s, Action.PickupObject, s2, PICK_APPLE, NAMES, completes_goal=True)


def test_B_of_irreversible_actions():
    s = make_state(held=(APPLE,))
    for verb in (Action.Done, Action.DropHandObject):
        assert optimality(s, verb, s, PICK_APPLE, NAMES, completes_goal=False) == math.inf
        assert optimality(s, verb, s, PICK_APPLE, NAMES, completes_goal=True) == 0.0


def test_B_of_a_failed_action_is_inf():
    s = make_state()
    # a blocked move leaves the state unchanged: without the rule its B would be (15 - 15) / 5 = 0
    assert optimality(s, Action.MoveAhead, s, PICK_APPLE, NAMES, completes_goal=False, succeeded=False) == math.inf
    assert optimality(s, Action.MoveAhead, s, PICK_APPLE, NAMES, completes_goal=False) == 0.0


# ---------------------------------------------------------------- features

def test_feature_sets_shapes_and_values():
    s = make_state(agent=(1.0, 2.0, 1.1), heading=math.pi / 2, tilt=0.3)
    assert feature_dim("paper") == 3 and feature_dim("default") == 5 and feature_dim("gaze") == 6
    p = features(s, "paper")
    assert p.dtype == torch.float32 and p.tolist() == pytest.approx([1.0, 2.0, 1.1])
    d = features(s, "default")
    assert d.shape == (5,)
    assert d.tolist() == pytest.approx([1.0, 2.0, 1.1, 0.0, 1.0], abs=1e-6)  # cos(pi/2) = 0, sin(pi/2) = 1
    assert features(s, "gaze").tolist() == pytest.approx([1.0, 2.0, 1.1, 0.0, 1.0, 0.3], abs=1e-6)
    # four headings at one spot: identical "paper" features, distinct "default" ones
    rows = {tuple(round(v, 4) for v in features(make_state(heading=h), "default").tolist())
            for h in (0.0, math.pi / 2, math.pi, -math.pi / 2)}
    assert len(rows) == 4


def test_features_of_a_stack_of_states():
    batch = torch.stack([make_state(agent=(1.0, 0.0, 1.0)), make_state(agent=(2.0, 0.0, 1.0), heading=math.pi)])
    f = features(batch, "default")
    assert f.shape == (2, 5)
    assert f[1].tolist() == pytest.approx([2.0, 0.0, 1.0, -1.0, 0.0], abs=1e-6)


def test_unknown_feature_set_lists_the_valid_names():
    with pytest.raises(ValueError, match="default.*gaze.*paper"):
        features(make_state(), "xyz")
    with pytest.raises(ValueError, match="expected one of"):
        feature_dim("nope")
    assert set(FEATURE_SETS) == {"paper", "default", "gaze"}


# ---------------------------------------------------------------- pi_theta

def test_policy_net_shape_and_parameter_count():
    net = PolicyNet(feature_dim("paper"))
    assert NUM_ACTIONS == 16
    n = sum(p.numel() for p in net.parameters())
    assert n == 3 * 100 + 100 + 100 * 100 + 100 + 100 * 16 + 16 == 12116
    assert net(torch.zeros(7, 3)).shape == (7, 16)
    assert sum(p.numel() for p in PolicyNet(5).parameters()) == 5 * 100 + 100 + 100 * 100 + 100 + 100 * 16 + 16
    relus = [m for m in net.modules() if isinstance(m, torch.nn.ReLU)]
    assert len(relus) == 2


def test_greedy_is_the_argmax_and_respects_the_mask():
    net = PolicyNet(3)
    last = net.mlp[-1]
    with torch.no_grad():  # logits = bias whatever the input
        last.weight.zero_()
        last.bias.copy_(torch.arange(16, dtype=torch.float32) % 7)  # max 6 at index 6 (and 13)
        last.bias[3] = 10.0
    x = torch.tensor([0.5, -1.0, 1.0])
    assert net.greedy(x) == 3
    mask = torch.ones(16, dtype=torch.bool)
    mask[3] = False
    assert net.greedy(x, mask) == 6     # first of the tied 6's
    with pytest.raises(ValueError, match="allows no action"):
        net.greedy(x, torch.zeros(16, dtype=torch.bool))
    with pytest.raises(ValueError, match="shape"):
        net.greedy(torch.zeros(2, 3))


