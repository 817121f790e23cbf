"""Goal tasks: parsing, validation against a scene, completion predicates."""
from __future__ import annotations

import json

import pytest
import torch
from tensordict import TensorDict

from llftc_bench.env.goals import GoalError, Status, load_goal, parse_goal, subgoal_done, validate_goal
from llftc_bench.sim.catalog import scene_objects
from llftc_bench.sim.layout import load_layout
from llftc_bench.sim.vocabulary import Action


def test_shipped_tasks_load():
    t = load_goal("configs/tasks/pickup_apple.json")
    assert len(t.subgoals) == 1 and t.subgoals[0].status is Status.PickUp and t.subgoals[0].verb is Action.PickupObject
    multi = load_goal("configs/tasks/fridge_apple_to_table.json")
    assert [g.status for g in multi.subgoals] == [Status.Open, Status.PickUp, Status.Put]
    assert multi.subgoals[2].target == "dining_table"


@pytest.mark.parametrize("raw, fragment", [
    ({"object": "apple", "status": "Eat"}, "status: 'Eat' is not a status; expected one of ['PickUp', 'Put'"),
    ({"object": "apple", "status": "Put"}, "receptacle: status Put needs a receptacle"),
    ({"object": "apple", "status": "PickUp", "receptacle": "table"}, "only status Put takes a receptacle"),
    ({"status": "PickUp"}, "object: missing or not a string"),
    ({"object": "apple", "status": "PickUp", "when": 3}, "unknown field(s) ['when']"),
    ({"subgoals": []}, "subgoals: expected a non-empty list"),
])
def test_malformed_task(raw, fragment):
    with pytest.raises(GoalError) as e:
        parse_goal(raw, "t")
    assert fragment in str(e.value)


def test_task_validated_against_scene_lists_what_it_has():
    objs = scene_objects(load_layout("kitchen"))
    validate_goal(parse_goal({"object": "apple", "status": "PickUp"}), "kitchen", objs)
    with pytest.raises(GoalError) as e:
        validate_goal(parse_goal({"subgoals": [{"object": "egg", "status": "PickUp"},
                                               {"object": "fridge", "status": "PickUp"},
                                               {"object": "apple", "status": "Put", "receptacle": "sofa"}]}),
                      "kitchen", objs)
    msg = str(e.value)
    assert "no object 'egg'; it has ['apple', 'mug', 'fridge', 'light_switch', 'counter', 'table']" in msg
    assert "'fridge' is not pickable" in msg
    assert "no receptacle 'sofa'; its receptacles: ['counter', 'fridge', 'table']" in msg


def test_bad_json_file(tmp_path):
    p = tmp_path / "t.json"
    p.write_text('{"object": "apple", ')
    with pytest.raises(GoalError, match="not valid JSON"):
        load_goal(p)
    with pytest.raises(GoalError, match="does not exist; shipped tasks"):
        load_goal(tmp_path / "missing.json")
    p.write_text(json.dumps({"object": "apple", "status": "pickup"}))
    with pytest.raises(GoalError, match=str(p)):
        load_goal(p)


def test_predicates_read_the_state():
    names = ("apple", "fridge", "light_switch")
    st = TensorDict({"held": torch.tensor([True, False, False]), "is_open": torch.tensor([False, True, False]),
                     "is_on": torch.tensor([False, False, False])}, [])
    assert subgoal_done(parse_goal({"object": "apple", "status": "PickUp"}).subgoals[0], st, names)
    assert subgoal_done(parse_goal({"object": "fridge", "status": "Open"}).subgoals[0], st, names)
    assert not subgoal_done(parse_goal({"object": "light_switch", "status": "ToggleOn"}).subgoals[0], st, names)
    put = parse_goal({"object": "apple", "status": "Put", "receptacle": "table"}).subgoals[0]
    assert not subgoal_done(put, st, names, {("apple", "table"): True})  # still held: not put
    st["held"][0] = False
    assert subgoal_done(put, st, names, {("apple", "table"): True})
