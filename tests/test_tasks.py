"""Goal tasks: parsing, validation against a scene, completion predicates."""
from __future__ import annotations

import json

import pytest

from llftc_bench.sim.actions.vocabulary import Action
from llftc_bench.sim.goals import (
    GOAL_DIR,
    GoalError,
    Status,
    advance,
    goal_task,
    holds,
    load_goal,
    parse_goal,
    validate_goal,
)
from llftc_bench.sim.scene.layout import load_layout, scene_objects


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


class Facts:
    """A scene's facts set by hand (what the predicates read, :class:`SceneFacts`)."""

    def __init__(self, held=None, open_=(), on=(), resting=()):
        self.held, self._open, self._on, self._resting = held, set(open_), set(on), set(resting)

    def on_receptacle(self, obj, receptacle):
        return (obj, receptacle) in self._resting

    def is_open(self, name):
        return name in self._open

    def is_on(self, name):
        return name in self._on


def test_predicates_read_the_scene():
    sub = lambda **raw: parse_goal(raw).subgoals[0]  # noqa: E731
    facts = Facts(held="apple", open_={"fridge"}, resting={("apple", "table")})
    assert holds(sub(object="apple", status="PickUp"), facts)
    assert not holds(sub(object="mug", status="PickUp"), facts)
    assert holds(sub(object="fridge", status="Open"), facts) and not holds(sub(object="fridge", status="Close"), facts)
    assert not holds(sub(object="light_switch", status="ToggleOn"), facts)
    assert holds(sub(object="light_switch", status="ToggleOff"), facts)
    put = sub(object="apple", status="Put", receptacle="table")
    assert not holds(put, facts)  # resting there but still held: not put
    facts.held = None
    assert holds(put, facts)


def test_advance_counts_sub_goals_in_order():
    task = goal_task("fridge_apple_to_table")  # Open(fridge), PickUp(apple), Put(apple -> dining_table)
    assert advance(task, 0, Facts(held="apple")) == 0  # the second holds, the first does not
    assert advance(task, 0, Facts(held="apple", open_={"fridge"})) == 2
    assert advance(task, 1, Facts(held="apple")) == 2  # the door closed again after it counted
    assert advance(task, 2, Facts(resting={("apple", "dining_table")})) == 3
    assert advance(task, 3, Facts()) == 3


def test_goal_task_forms_agree():
    by_name = goal_task("fridge_apple_to_table")
    path = GOAL_DIR / "fridge_apple_to_table.json"
    raw = json.loads(path.read_text())
    assert goal_task(by_name) is by_name
    assert goal_task(path).subgoals == goal_task(str(path)).subgoals == by_name.subgoals
    assert goal_task(raw).subgoals == goal_task(raw["subgoals"]).subgoals == by_name.subgoals
    assert goal_task(raw["subgoals"][0]).subgoals == (by_name.subgoals[0],)
