"""Registries known by name before what they name is imported (LazyRegistry), and every
shipped registry's entries resolving to the classes of those names."""
from __future__ import annotations

import subprocess
import sys

import pytest

from llftc_bench.llftc.registry import INITIAL_POLICIES, SELECTIONS
from llftc_bench.methods import METHODS
from llftc_bench.registry import LazyRegistry
from llftc_bench.sim.robot.backends import GRASP_BACKENDS, NAVIGATION_BACKENDS


def test_a_name_is_imported_on_its_first_lookup_only():
    code = ("import sys\n"
            "from llftc_bench.registry import LazyRegistry\n"
            "r = LazyRegistry({'od': 'collections:OrderedDict', 'frac': 'fractions:Fraction'})\n"
            "before = 'fractions' in sys.modules\n"
            "names = list(r); member = 'frac' in r\n"
            "listed = 'fractions' in sys.modules\n"
            "cls = r['frac']\n"
            "print(before, listed, names, member, cls.__name__, 'fractions' in sys.modules, len(r))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True).stdout
    assert out.split() == ["False", "False", "['od',", "'frac']", "True", "Fraction", "True", "2"]


def test_set_delete_and_equality_behave_like_a_dict():
    import collections

    r = LazyRegistry({"od": "collections:OrderedDict"})
    r["counter"] = collections.Counter
    assert list(r) == ["od", "counter"]
    assert r == {"od": collections.OrderedDict, "counter": collections.Counter}
    r["od"] = dict  # a bound object replaces the path
    assert r["od"] is dict
    del r["counter"]
    assert list(r) == ["od"] and "counter" not in r
    with pytest.raises(KeyError):
        r["nope"]


def test_a_malformed_path_or_a_class_under_another_name_is_an_error():
    with pytest.raises(ValueError, match="'x': path 'collections.OrderedDict' is not 'package.module:Attribute'"):
        LazyRegistry({"x": "collections.OrderedDict"})
    r = LazyRegistry({"teleport": "llftc_bench.sim.robot.navigation:PhysicalNavigation"})
    with pytest.raises(LookupError, match="whose name is 'physical'"):
        r["teleport"]


@pytest.mark.parametrize("registry", [METHODS, INITIAL_POLICIES, SELECTIONS, NAVIGATION_BACKENDS, GRASP_BACKENDS],
                         ids=["methods", "initial_policies", "selections", "navigation", "grasp"])
def test_every_shipped_entry_resolves_to_a_class_of_its_name(registry):
    for name in registry:
        cls = registry[name]
        assert isinstance(cls, type), (name, cls)
        assert getattr(cls, "name", name) == name


def test_the_shipped_names_in_order():
    from llftc_bench.protocol.plan import BASELINES, method_names

    assert method_names() == [*METHODS, *BASELINES]  # --method lists the registry, then the baselines
    assert all(METHODS.path_of(name).startswith("llftc_bench.methods.") for name in METHODS if METHODS.path_of(name))
    assert list(NAVIGATION_BACKENDS) == ["physical", "teleport"]
    assert list(GRASP_BACKENDS) == ["magic", "physical"]
    assert list(INITIAL_POLICIES) == ["rrt", "random", "rrt_paper", "rrt_focused"]
    from llftc_bench.methods import GEM, OnlineEWC

    assert METHODS["gem"] is GEM and METHODS["ewc_online"] is OnlineEWC
