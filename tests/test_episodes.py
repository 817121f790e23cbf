"""Episode bookkeeping: loop erasure of a completed episode's pairs, the random actor, cycle matrices."""
from __future__ import annotations

import io
import math

import numpy as np
import pytest
import torch

from llftc_bench.agents.actors import RandomActor
from llftc_bench.agents.rollout import Pair, erase_loops
from llftc_bench.sim.actions.vocabulary import NUM_ACTIONS


def pair(name: str, key) -> Pair:
    return Pair(name, 0, -1, 0.0, key)  # the name stands in for the features


def test_erase_loops_drops_detours_back_to_a_pose():
    # poses A -> B -> C -> B -> D: the detour B -> C -> B is dropped, so the path acts from A, B, D
    pairs = [pair("a1", "A"), pair("b1", "B"), pair("c1", "C"), pair("b2", "B"), pair("d1", "D")]
    assert [p.features for p in erase_loops(pairs)] == ["a1", "b2", "d1"]


def test_erase_loops_nested_and_back_to_start():
    # A B A C D C E: first loop A..A erased (keeps the last action from A), then C..C
    pairs = [pair(n, k) for n, k in [("a1", "A"), ("b1", "B"), ("a2", "A"), ("c1", "C"), ("d1", "D"),
                                      ("c2", "C"), ("e1", "E")]]
    assert [p.features for p in erase_loops(pairs)] == ["a2", "c2", "e1"]
    assert erase_loops([]) == []
    no_loop = [pair("x", 1), pair("y", 2)]
    assert erase_loops(no_loop) == no_loop


def test_random_actor_draws_uniformly_among_the_valid_actions():
    r = RandomActor(seed=3)
    valid = torch.zeros(NUM_ACTIONS, dtype=torch.bool)
    valid[[2, 5, 9]] = True
    draws = [r.sample(valid) for _ in range(300)]
    assert set(draws) == {2, 5, 9}
    assert all(70 < draws.count(a) < 130 for a in (2, 5, 9))
    with pytest.raises(ValueError, match="no True"):
        r.sample(torch.zeros(NUM_ACTIONS, dtype=torch.bool))


def test_random_actor_is_seeded_as_the_random_method_was_and_survives_a_checkpoint():
    a = RandomActor(seed=7)
    valid = torch.ones(NUM_ACTIONS, dtype=torch.bool)
    # the generator the random method had: torch.Generator().manual_seed(seed), one torch.randint per draw
    gen = torch.Generator().manual_seed(7)
    assert [a.sample(valid) for _ in range(5)] == [int(torch.randint(NUM_ACTIONS, (1,), generator=gen))
                                                   for _ in range(5)]
    blob = io.BytesIO()
    torch.save(a.state_dict(), blob)
    blob.seek(0)
    b = RandomActor(seed=0)  # another seed: everything must come from the state
    b.load_state_dict(torch.load(blob, weights_only=True))
    assert [a.sample(valid) for _ in range(5)] == [b.sample(valid) for _ in range(5)]


def test_pass_matrices_chain_the_passes():
    from llftc_bench.protocol.assemble import pass_matrices
    from llftc_bench.protocol.results import PolicyResults

    # T = 2, 3 passes; pass 1 = rows 0..2, pass 2 starts from pass 1's last row, pass 3 from pass 2's
    m = {"success": [[0, 0], [1, 0], [1, 1]], "actions": [[9, 9], [5, 9], [5, 4]],
         "c1.1": {"success": [0, 1], "actions": [9, 4]}, "c1.2": {"success": [1, 1], "actions": [3, 3]},
         "c2.1": {"success": [1, 0], "actions": [2, 9]}, "c2.2": {"success": [1, 1], "actions": [2, 2]}}
    out = pass_matrices(PolicyResults.from_json(m), 2, 3)
    assert [out[e][0] for e in range(3)] == [[[0, 0], [1, 0], [1, 1]], [[1, 1], [0, 1], [1, 1]],
                                             [[1, 1], [1, 0], [1, 1]]]
    assert out[2][1] == [[3, 3], [2, 9], [2, 2]]
    del m["c1.1"]  # eval.pass_rows: pass 2 has its end row only; passes 1 and 3 stay whole
    assert sorted(pass_matrices(PolicyResults.from_json(m), 2, 3)) == [0, 2]
    single = PolicyResults.from_json({"success": [[0]], "actions": [[1]]})
    assert pass_matrices(single, 1, 3) == {}  # not tested


def _always(verb: int) -> torch.nn.Module:
    """A pi_theta whose logits prefer ``verb`` everywhere (zero weights, a bias)."""
    from llftc_bench.llftc.features import feature_dim
    from llftc_bench.llftc.policy_net import PolicyNet
    net = PolicyNet(feature_dim("default"), hidden=(4,))
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.mlp[-1].bias[verb] = 1.0
    return net


def test_cut_loops_ends_a_greedy_cycle_as_the_budget_and_keeps_a_non_cycle(env_cache):
    """Always RotateLeft on the real kitchen: the state of action 0 comes back after 4
    quarter turns (to the key's rounding), so the cut ends the episode before action 4 is
    chosen, counted as the whole budget; uncut, the same episode runs all 40 actions and
    fails too."""
    from llftc_bench.agents.actors import GreedyActor
    from llftc_bench.agents.rollout import run_episode
    from llftc_bench.sim.actions.vocabulary import Action
    env = env_cache("kitchen", navigation="teleport")
    actor = GreedyActor(_always(int(Action.RotateLeft)), "default")
    cut = run_episode(env, actor, seed=5, max_actions=40, feature_set="default", start="lattice", cut_loops=True)
    full = run_episode(env, actor, seed=5, max_actions=40, feature_set="default", start="lattice")
    assert (cut.success, cut.actions, full.success, full.actions) == (False, 40, False, 40)
    assert cut.chosen_by == {"pi_theta": 4} and full.chosen_by == {"pi_theta": 40}
    assert cut.reason.startswith("cycle: the state of action 4 repeated")
    # MoveAhead into the room's free space: no repeat until a wall stops it; then the failed
    # verb is masked, the next best is chosen, and the pose never comes back exactly
    # as it was with the same failed set before the budget -- nothing is cut early
    ahead = GreedyActor(_always(int(Action.MoveAhead)), "default")
    res = run_episode(env, ahead, seed=5, max_actions=6, feature_set="default", start="lattice", cut_loops=True)
    assert res.chosen_by == {"pi_theta": 6}


def test_escape_loops_takes_the_next_best_verb_where_the_best_led_back(env_cache):
    """Logits RotateLeft 3 > RotateRight 2 > MoveAhead 1 > the rest 0, on the real kitchen.
    Four RotateLeft bring back the state of action 0; escaping, the actor avoids RotateLeft
    there and turns right, which brings back the states of actions 3, 2, 1 (where only
    RotateLeft was taken) and then of action 0 again, where RotateLeft and RotateRight were
    both taken: MoveAhead. The plain cut ends the same episode at action 4."""
    from llftc_bench.agents.actors import GreedyActor
    from llftc_bench.agents.rollout import run_episode
    from llftc_bench.sim.actions.vocabulary import Action
    env = env_cache("kitchen", navigation="teleport")
    net = _always(int(Action.RotateLeft))
    with torch.no_grad():
        net.mlp[-1].bias[int(Action.RotateLeft)] = 3.0
        net.mlp[-1].bias[int(Action.RotateRight)] = 2.0
        net.mlp[-1].bias[int(Action.MoveAhead)] = 1.0
    actor = GreedyActor(net, "default")
    verbs: list[int] = []
    propose = actor.propose

    def recording(env_, last_success):
        prop = propose(env_, last_success)
        verbs.append(int(prop.verb))
        return prop
    actor.propose = recording
    res = run_episode(env, actor, seed=5, max_actions=9, feature_set="default", start="lattice",
                      cut_loops=True, escape_loops=True)
    L, R, A = int(Action.RotateLeft), int(Action.RotateRight), int(Action.MoveAhead)
    assert verbs == [L, L, L, L, R, R, R, R, A]
    assert (res.success, res.actions, res.chosen_by) == (False, 9, {"pi_theta": 9})
    verbs.clear()
    cut = run_episode(env, actor, seed=5, max_actions=9, feature_set="default", start="lattice", cut_loops=True)
    assert verbs == [L, L, L, L] and cut.actions == 9 and cut.reason.startswith("cycle: the state of action 4")
    assert GreedyActor.can_avoid(set(range(1, 16))) is False and GreedyActor.can_avoid({L, R}) is True


def test_loop_erasure_keeps_every_sub_goal_of_a_multi_step_task(env_cache):
    """pi on the real kitchen's light -> mug -> counter task (seed 2: 47 actions). After the
    toggle the robot acts again from the same pose; a pose key without the sub-goal index
    read that as a loop and erased the toggle, so pi_theta never saw the first sub-goal's
    action (suite long: 0.0 test success on every task). With the index, all three
    completing pairs (B = -inf) survive, in order."""
    from llftc_bench.agents.actors import ExploreActor
    from llftc_bench.agents.rollout import run_episode
    from llftc_bench.llftc.initial_policy import FocusedRRTPolicy
    from llftc_bench.sim.actions.vocabulary import Action
    env = env_cache("configs/scenes/variants/kitchen_fridge.yaml", "teleport", task="light_mug_to_counter")
    res = run_episode(env, ExploreActor(FocusedRRTPolicy(), np.random.default_rng(2)), 2, 200, "default",
                      keep_pairs=True, start="lattice")
    assert res.success and res.actions == 47
    done = [Action(p.verb) for p in erase_loops(res.pairs) if p.B == -math.inf]
    assert done == [Action.ToggleObjectOn, Action.PickupObject, Action.PutObject]
    # the same pairs keyed by pose alone (the old key) lose the toggle
    posed = [Pair(p.features, p.verb, p.obj, p.B, p.pose[:-1]) for p in res.pairs]
    assert [Action(p.verb) for p in erase_loops(posed) if p.B == -math.inf] == [Action.PickupObject, Action.PutObject]
