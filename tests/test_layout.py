"""Scene files: the shipped ones parse; an invalid one names its field, value and fix."""
from __future__ import annotations

import math

import pytest
import yaml

from llftc_bench.sim.household import SCENE_IDS
from llftc_bench.sim.layout import SCENE_DIR, LayoutError, load_layout, parse_layout, shipped_scenes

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
