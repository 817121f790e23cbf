"""Scene files: the shipped ones parse; an invalid one names its field, value and fix; the
object catalog answers each scene's capabilities as its file says."""
from __future__ import annotations

import math

import pytest
import yaml

from llftc_bench.sim.actions.vocabulary import Action
from llftc_bench.sim.scene.catalog import Capability
from llftc_bench.sim.scene.ids import SCENE_IDS
from llftc_bench.sim.scene.layout import (
    SCENE_DIR,
    LayoutError,
    load_layout,
    parse_layout,
    scene_objects,
    shipped_scenes,
)

SCENES = tuple(SCENE_IDS)


def kitchen_raw() -> dict:
    return yaml.safe_load((SCENE_DIR / "kitchen.yaml").read_text())


def test_shipped_scenes_parse():
    assert tuple(sorted(SCENES)) == tuple(shipped_scenes())
    lay = load_layout("kitchen")
    assert lay.room == (5.0, 4.0)
    assert lay.bounds == (-2.5, -2.0, 2.5, 2.0)
    assert [f.name for f in lay.furniture] == ["counter", "table"]
    assert lay.objects["apple"].support == "counter" and lay.objects["apple"].offset == (0.3, 0.0)
    assert math.isclose(lay.fridge_yaw, math.pi)
    assert load_layout("dining").objects["apple"].support == "fridge"


@pytest.mark.parametrize("edit, fragment", [
    (lambda r: r.pop("room"), "room: missing (required)"),
    (lambda r: r.update(room=[5.0, -1]), "room: got [5.0, -1], expected a list of two positive numbers"),
    (lambda r: r["furniture"][1].update(kind="bed"), "furniture[1].kind: got 'bed', expected one of ['table', 'counter', 'sofa']"),
    (lambda r: r["objects"]["apple"].update(support="shelf"), "objects.apple.support: got 'shelf'"),
    (lambda r: r["robot"].update(position=[9.0, 0.0]), "robot.position: got [9.0, 0.0], expected a point inside the room"),
    (lambda r: r.update(colour="red"), "colour: got 'red', expected no such field"),
    (lambda r: r["furniture"][0].update(height="tall"), "furniture[0].height: got 'tall', expected a number"),
])
def test_invalid_scene_file_names_the_field(edit, fragment):
    raw = kitchen_raw()
    edit(raw)
    with pytest.raises(LayoutError) as e:
        parse_layout(raw, "my_scene.yaml")
    assert "my_scene.yaml" in str(e.value)
    assert fragment in str(e.value)


def test_all_problems_reported_at_once():
    raw = kitchen_raw()
    raw["furniture"][1]["kind"] = "bed"
    raw["objects"]["mug"]["support"] = "nowhere"
    with pytest.raises(LayoutError) as e:
        parse_layout(raw, "x.yaml")
    assert "furniture[1].kind" in str(e.value) and "objects.mug.support" in str(e.value)


def test_unknown_scene_name_lists_the_shipped_ones():
    with pytest.raises(LayoutError, match=r"shipped scenes: \['dining', 'kitchen'"):
        load_layout("garage")


def test_malformed_yaml(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(LayoutError, match="not valid YAML"):
        load_layout(p)


# ---------------------------------------------------------------- the object catalog

FIXED = ("apple", "mug", "fridge", "light_switch")
#: per shipped scene, read off its configs/scenes/*.yaml by hand: furniture in file order,
#: the receptacles in layout order (sofa, bookshelf and partition are not receptacles)
CATALOG = {
    "kitchen": (("counter", "table"), ("counter", "table", "fridge")),
    "kitchen_island": (("island", "counter", "side_table"), ("island", "counter", "side_table", "fridge")),
    "dining": (("dining_table", "sideboard"), ("dining_table", "sideboard", "fridge")),
    "living": (("sofa", "coffee_table", "side_table", "bookshelf"), ("coffee_table", "side_table", "fridge")),
    "studio": (("partition", "desk", "counter"), ("desk", "counter", "fridge")),
}


@pytest.mark.parametrize("scene", SCENES)
def test_catalog_answers_each_shipped_scene_as_its_layout_says(scene):
    furniture, receptacles = CATALOG[scene]
    objs = scene_objects(load_layout(scene))
    assert objs.names == FIXED + furniture
    assert objs.pickable == {"apple", "mug"}
    assert objs.openable == {"fridge"} and objs.toggleable == {"light_switch"}
    assert objs.receptacle_names == receptacles and objs.receptacles == set(receptacles)
    assert objs.verbs("apple") == objs.verbs("mug") == (Action.PickupObject,)
    assert objs.verbs("fridge") == (Action.PutObject, Action.OpenObject, Action.CloseObject)
    assert objs.capabilities("fridge") == {Capability.OPENABLE, Capability.RECEPTACLE}
    assert objs.verbs("light_switch") == (Action.ToggleObjectOn, Action.ToggleObjectOff)
    for f in furniture:
        assert objs.verbs(f) == ((Action.PutObject,) if f in receptacles else ())
    assert objs.object_verbs["light_switch"] == (Action.ToggleObjectOn, Action.ToggleObjectOff)
    assert objs.verbs("egg") == ()


def test_furniture_receptacle_flag_overrides_its_kind():
    raw = kitchen_raw()
    raw["furniture"][1]["receptacle"] = False  # the table
    raw["furniture"].append({"name": "couch", "kind": "sofa", "center": [-1.5, 1.5], "half_size": [0.5, 0.3],
                             "height": 0.45, "receptacle": True})
    objs = scene_objects(parse_layout(raw, "k.yaml"))
    assert objs.receptacle_names == ("counter", "couch", "fridge")
    assert objs.with_capability("receptacle") == {"counter", "couch", "fridge"}


def test_furniture_may_not_take_a_catalog_name():
    raw = kitchen_raw()
    raw["furniture"][1]["name"] = "fridge"
    with pytest.raises(LayoutError, match=r"furniture: got 'fridge', expected a name other than the reserved "
                                          r"\['apple', 'fridge', 'light_switch', 'mug'\]"):
        parse_layout(raw, "k.yaml")
