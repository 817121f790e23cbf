"""The paper's pieces (llftc_bench.llftc): diff, B, features, pi_theta, pi.

Every number below is worked out by hand in the comments; states are small hand-built
TensorDicts (no simulator).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from llftc_bench.llftc.diff import diff
from llftc_bench.llftc.features import FEATURE_SETS, feature_dim, features
from llftc_bench.llftc.initial_policy import (
    FocusedRRTPolicy,
    PaperRRTPolicy,
    RandomPolicy,
    RRTPolicy,
    applicable_verbs,
)
from llftc_bench.llftc.optimality import MIN_GOAL_DISTANCE, goal_state, optimality
from llftc_bench.llftc.policy_net import PolicyNet
from llftc_bench.llftc.registry import INITIAL_POLICIES
from llftc_bench.sim import state as S
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS, Action
from llftc_bench.sim.goals import Status, SubGoal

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


def test_movement_B_is_bit_for_bit_eq2_from_diff_and_goal_state():
    """optimality's movement case skips building the goal state; it must give exactly what
    Eq. 2 computed from diff and goal_state gives (the test rows rank candidates by it)."""
    g = torch.Generator().manual_seed(1)
    for k in range(300):
        vis = lambda: tuple(torch.nonzero(torch.rand(4, generator=g) < 0.5).flatten().tolist())  # noqa: E731
        pos = torch.randn(4, 3, generator=g)
        s = make_state(agent=tuple(torch.randn(3, generator=g).tolist()), visible=vis(), object_pos=pos.tolist())
        moved = pos + (torch.rand(4, 3, generator=g) < 0.3) * torch.randn(4, 3, generator=g) * 0.1
        s2 = make_state(agent=tuple(torch.randn(3, generator=g).tolist()), visible=vis(), object_pos=moved.tolist())
        if k % 10 == 0:  # the agent on the target: the floored denominator
            s = make_state(agent=tuple(pos[APPLE].tolist()), visible=vis(), object_pos=pos.tolist())
        for goal in (PICK_APPLE, PUT_APPLE):
            gs = goal_state(s, goal, NAMES)
            i = NAMES.index(goal.target)
            d = max(float(torch.linalg.vector_norm(s[S.AGENT_POS].double() - s[S.OBJECT_POS][i].double())),
                    MIN_GOAL_DISTANCE)
            ref = (diff(s2, gs) - diff(s, gs)) / d
            assert optimality(s, Action.MoveAhead, s2, goal, NAMES, completes_goal=False) == ref


def test_diff_rejects_states_of_different_scenes():
    s = make_state()
    other = s.clone()
    other[S.VISIBLE] = torch.zeros(3, dtype=torch.bool)
    with pytest.raises(ValueError, match="same scene"):
        diff(s, other)


# ---------------------------------------------------------------- goal state and B (Eq. 2)

def test_goal_state_is_agent_at_target_also_seeing_it():
    s = make_state(agent=(0.0, 0.0, 1.0), visible=(CUP,), reachable=(CUP,))
    g = goal_state(s, PICK_APPLE, NAMES)
    assert g[S.AGENT_POS].tolist() == [3.0, 4.0, 1.0]          # the apple's position
    assert g[S.VISIBLE].tolist() == [True, True, False, False]  # what it sees, plus the apple
    assert g[S.REACHABLE].tolist() == [True, True, False, False]
    assert s[S.AGENT_POS].tolist() == [0.0, 0.0, 1.0]           # input untouched
    assert s[S.VISIBLE].tolist() == [False, True, False, False]
    # Put: the target is the receptacle
    gp = goal_state(s, PUT_APPLE, NAMES)
    assert gp[S.AGENT_POS].tolist() == pytest.approx([5.0, 5.0, 0.7])
    assert gp[S.VISIBLE].tolist() == [False, True, False, True]


def test_B_does_not_reward_looking_away_from_other_objects():
    # the cup is in view and stays out of view after turning: diff(s, g) = 5 + 10 * |{cup} sym-diff
    # {cup, apple}| = 15; diff(s', g) = 5 + 10 * |{} sym-diff {cup, apple}| = 25 -> B = (25 - 15) / 5 = +2
    s = make_state(agent=(0.0, 0.0, 1.0), visible=(CUP,))
    s2 = make_state(agent=(0.0, 0.0, 1.0))
    assert optimality(s, Action.RotateLeft, s2, PICK_APPLE, NAMES, completes_goal=False) == pytest.approx(2.0)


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
    assert set(FEATURE_SETS) == {"paper", "default", "gaze", "egocentric", "egocentric_seen", "goal"}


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


# ---------------------------------------------------------------- initial policy pi

BOUNDS = (-4.0, -4.0, 6.0, 6.0)


def test_registry():
    assert INITIAL_POLICIES == {"rrt": RRTPolicy, "random": RandomPolicy, "rrt_paper": PaperRRTPolicy,
                                "rrt_focused": FocusedRRTPolicy}
    assert (FocusedRRTPolicy().p_interact, FocusedRRTPolicy().p_look, FocusedRRTPolicy().goal_seek) == (0.05, 0.0, True)
    assert RRTPolicy().goal_seek and not PaperRRTPolicy().goal_seek  # the paper's one heuristic only
    assert PaperRRTPolicy(goal_seek=True).goal_seek and PaperRRTPolicy().p_interact == RRTPolicy().p_interact


@pytest.mark.parametrize("cls", [RRTPolicy, RandomPolicy])
def test_goal_action_when_target_reachable(cls):
    pi = cls()
    s = make_state(visible=(APPLE, CUP), reachable=(APPLE, CUP))
    pi.reset(s, BOUNDS)
    rng = np.random.default_rng(0)
    for _ in range(20):
        assert pi.act(s, PICK_APPLE, NAMES, True, rng) == (Action.PickupObject, APPLE)
    # Put: the verb goes to the receptacle
    s_put = make_state(visible=(TABLE,), reachable=(TABLE,), held=(APPLE,))
    assert pi.act(s_put, PUT_APPLE, NAMES, True, rng) == (Action.PutObject, TABLE)


@pytest.mark.parametrize("cls", [RRTPolicy, RandomPolicy])
def test_failed_goal_action_is_not_repeated_at_once(cls):
    pi = cls()
    s = make_state(visible=(APPLE,), reachable=(APPLE,))
    pi.reset(s, BOUNDS)
    rng = np.random.default_rng(1)
    assert pi.act(s, PICK_APPLE, NAMES, True, rng) == (Action.PickupObject, APPLE)
    other = pi.act(s, PICK_APPLE, NAMES, False, rng)   # the pickup failed: re-ask
    assert other != (Action.PickupObject, APPLE)
    assert pi.act(s, PICK_APPLE, NAMES, True, rng) == (Action.PickupObject, APPLE)  # then try again


def quiet_rrt(**kw) -> RRTPolicy:
    """RRT without the random interactions and gaze moves, so steering is deterministic."""
    return RRTPolicy(p_interact=0.0, p_look=0.0, **kw)


@pytest.mark.parametrize("y_range, turn", [((0.5, 0.6), Action.RotateLeft), ((-0.6, -0.5), Action.RotateRight)])
def test_rrt_rotates_toward_a_target_behind_then_moves(y_range, turn):
    pi = quiet_rrt()
    s = make_state(agent=(0.0, 0.0, 1.0), heading=0.0)   # facing +x
    # the room is a small box behind the robot, slightly to its left (y > 0) or right (y < 0):
    # bearing atan2(0.55, -2.5) = +2.92 rad -> turn left (CCW); atan2(-0.55, -2.5) = -2.92 -> turn right
    pi.reset(s, (-3.0, y_range[0], -2.0, y_range[1]))
    rng = np.random.default_rng(2)
    assert pi.act(s, PICK_APPLE, NAMES, True, rng) == (turn, -1)
    target = pi.target
    assert -3.0 <= target[0] <= -2.0 and y_range[0] <= target[1] <= y_range[1]
    # keep turning while the bearing is off by more than pi/4 (heading pi/2: off by 1.35 rad)
    h = math.pi / 2 if turn is Action.RotateLeft else -math.pi / 2
    assert pi.act(make_state(heading=h), PICK_APPLE, NAMES, True, rng) == (turn, -1)
    # facing it (heading pi: off by 0.22 rad): move ahead, same target
    assert pi.act(make_state(heading=math.pi), PICK_APPLE, NAMES, True, rng) == (Action.MoveAhead, -1)
    assert pi.target == target


def test_rrt_resamples_after_a_failure_and_never_repeats_it():
    pi = quiet_rrt()
    s = make_state(agent=(0.0, 0.0, 1.0), heading=0.0)
    pi.reset(s, BOUNDS)
    rng = np.random.default_rng(3)
    previous = pi.act(s, PICK_APPLE, NAMES, True, rng)
    targets = {pi.target}
    for _ in range(30):                   # the trainer re-asks after every failure, state unchanged
        choice = pi.act(s, PICK_APPLE, NAMES, False, rng)
        assert choice != previous, "a failing choice was repeated right away"
        targets.add(pi.target)
        previous = choice
    assert len(targets) == 31             # a fresh target after every failed move or rotation


def test_rrt_blocked_with_every_target_ahead_takes_another_move():
    # the only free space is straight ahead, so every resampled target says MoveAhead again:
    # after max_resamples the policy falls back to a random other navigation verb
    pi = quiet_rrt()
    s = make_state(agent=(0.0, 0.0, 1.0), heading=0.0)
    pi.reset(s, (2.0, -0.2, 3.0, 0.2))
    rng = np.random.default_rng(11)
    assert pi.act(s, PICK_APPLE, NAMES, True, rng) == (Action.MoveAhead, -1)
    nxt = pi.act(s, PICK_APPLE, NAMES, False, rng)
    assert nxt[0] in (Action.MoveBack, Action.MoveLeft, Action.MoveRight, Action.RotateLeft, Action.RotateRight)
    assert pi.act(s, PICK_APPLE, NAMES, True, rng) == (Action.MoveAhead, -1)   # that one worked: steer again


def test_rrt_drops_a_blocked_target_even_when_it_does_something_else_next():
    pi = quiet_rrt()
    s = make_state(agent=(0.0, 0.0, 1.0), heading=0.0)
    pi.reset(s, BOUNDS)
    rng = np.random.default_rng(12)
    pi.act(s, PICK_APPLE, NAMES, True, rng)
    blocked = pi.target
    pi.p_look = 1.0                         # force the next choice to be a gaze move
    assert pi.act(s, PICK_APPLE, NAMES, False, rng)[0] in (Action.LookUp, Action.LookDown)
    pi.p_look = 0.0
    pi.act(s, PICK_APPLE, NAMES, True, rng)
    assert pi.target is not None and pi.target != blocked


def test_rrt_resamples_when_the_target_is_reached():
    pi = quiet_rrt()
    s = make_state(agent=(0.0, 0.0, 1.0))
    pi.reset(s, BOUNDS)
    rng = np.random.default_rng(4)
    pi.act(s, PICK_APPLE, NAMES, True, rng)
    tx, ty = pi.target
    at = make_state(agent=(tx + 0.1, ty, 1.0))          # within goal_radius (0.3 m)
    pi.act(at, PICK_APPLE, NAMES, True, rng)
    assert pi.target != (tx, ty)
    assert math.hypot(pi.target[0] - tx - 0.1, pi.target[1] - ty) >= pi.goal_radius


def test_rrt_samples_only_free_points():
    pi = quiet_rrt(is_free=lambda x, y: x > 1.0 and y < 0.0)
    s = make_state(agent=(0.0, 0.0, 1.0))
    pi.reset(s, BOUNDS)
    rng = np.random.default_rng(5)
    for _ in range(50):
        pi.act(s, PICK_APPLE, NAMES, False, rng)  # every call a failure -> resample
        assert pi.target[0] > 1.0 and pi.target[1] < 0.0
    never = quiet_rrt(is_free=lambda x, y: False, max_samples=50)
    never.reset(s, BOUNDS)
    with pytest.raises(ValueError, match="no free target"):
        never.act(s, PICK_APPLE, NAMES, True, rng)


def test_rrt_occasional_interaction_and_look_rates():
    # with a reachable cup (not the goal): interaction with prob p_interact = 1/3,
    # else LookUp/LookDown with prob 2/3 * 0.05 = 0.0333, else a move or rotation
    pi = RRTPolicy()
    s = make_state(visible=(CUP,), reachable=(CUP,))
    pi.reset(s, BOUNDS)
    rng = np.random.default_rng(6)
    n = 10000
    verbs = [pi.act(s, PICK_APPLE, NAMES, True, rng)[0] for _ in range(n)]
    inter = sum(v in (Action.PickupObject, Action.OpenObject, Action.ToggleObjectOn) for v in verbs) / n
    look = sum(v in (Action.LookUp, Action.LookDown) for v in verbs) / n
    # 5 binomial standard deviations: sqrt(1/3 * 2/3 / 1e4) = 0.0047 -> 0.024; sqrt(.0333 * .9667 / 1e4) = 0.0018 -> 0.009
    assert inter == pytest.approx(1 / 3, abs=0.024)
    assert look == pytest.approx(0.0333, abs=0.009)


def test_rrt_needs_reset_and_valid_bounds():
    pi = RRTPolicy()
    with pytest.raises(RuntimeError, match="reset"):
        pi.act(make_state(), PICK_APPLE, NAMES, True, np.random.default_rng(0))
    with pytest.raises(ValueError, match="x_min, y_min, x_max, y_max"):
        pi.reset(make_state(), (1.0, 0.0, 0.0, 1.0))


def _frequencies(pi, s, n, seed):
    rng = np.random.default_rng(seed)
    counts: dict[tuple[Action, int], int] = {}
    for _ in range(n):
        c = pi.act(s, PICK_APPLE, NAMES, True, rng)
        counts[c] = counts.get(c, 0) + 1
    return {c: k / n for c, k in counts.items()}


def _close(freq, p, n):
    # 5 binomial standard deviations: a correct implementation fails with probability < 1e-6
    # per check, while the likely mistakes (e.g. 1/5 instead of 1/6 for a move) are > 10 sigma off
    return abs(freq - p) <= 5 * math.sqrt(p * (1 - p) / n)


def test_random_policy_distribution_without_reachable_objects():
    n = 12000
    s = make_state(visible=(CUP,))   # visible but nothing reachable: k in {0, 1}
    freq = _frequencies(RandomPolicy(), s, n, seed=7)
    moves = (Action.MoveAhead, Action.MoveBack, Action.RotateLeft, Action.RotateRight)
    assert set(freq) == {(m, -1) for m in moves}
    for m in moves:              # 1/2 (k) x 1/2 (which of the pair) = 1/4
        assert _close(freq[(m, -1)], 0.25, n), (m, freq[(m, -1)])


def test_random_policy_distribution_with_reachable_objects():
    n = 12000
    s = make_state(visible=(CUP, BOWL), reachable=(CUP, BOWL))   # goal apple not reachable: k in {0, 1, 2}
    freq = _frequencies(RandomPolicy(), s, n, seed=8)
    for m in (Action.MoveAhead, Action.MoveBack, Action.RotateLeft, Action.RotateRight):
        assert _close(freq[(m, -1)], 1 / 6, n), (m, freq[(m, -1)])   # 1/3 x 1/2
    # k = 2 (1/3): object uniform over {cup, bowl} (1/2), verb uniform over its 3 applicable ones
    # (gripper empty, closed, off: Pickup, Open, ToggleOn) -> 1/18 each
    verbs = applicable_verbs(s, CUP)
    assert verbs == [Action.PickupObject, Action.OpenObject, Action.ToggleObjectOn]
    for obj in (CUP, BOWL):
        for v in verbs:
            assert _close(freq[(v, obj)], 1 / 18, n), (v, obj, freq[(v, obj)])
    assert len(freq) == 4 + 6


def test_random_policy_varies_when_reasked_after_failures():
    pi = RandomPolicy()
    s = make_state()
    rng = np.random.default_rng(9)
    choices = [pi.act(s, PICK_APPLE, NAMES, False, rng) for _ in range(40)]
    assert len(set(choices)) == 4
    # no run of 10 identical choices (chance for a fair draw: 40 x (1/4)^9 < 2e-4)
    assert all(len(set(choices[i:i + 10])) > 1 for i in range(31))


def test_object_verbs_restrict_interactions():
    s = make_state(visible=(CUP, TABLE), reachable=(CUP, TABLE), held=(BOWL,))
    pi = RandomPolicy(object_verbs={"cup": {Action.PickupObject}, "table": {Action.PutObject}})
    freq = _frequencies(pi, s, 3000, seed=10)
    # holding the bowl: cup's Pickup is not applicable, so only (Put, table) remains
    inter = {c for c in freq if c[1] != -1}
    assert inter == {(Action.PutObject, TABLE)}
