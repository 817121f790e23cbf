"""No import cycle among llftc_bench's modules, type-only and deferred imports included.

The layers contract of ``pyproject.toml`` (tests/test_layers.py) orders the packages but says
nothing inside one: two modules of ``sim`` could import each other and both checks would pass.
A cycle makes the import order matter (which module is half-initialised when the other runs)
and leaves no module of the two to read first, so it is refused here too. The graph is
grimp's (what import-linter is built on): it counts an import inside a function and one
under ``TYPE_CHECKING`` like any other, since each still ties the two modules together.
"""
from __future__ import annotations

import sys
from pathlib import Path

import grimp

import llftc_bench

REPO = Path(__file__).resolve().parents[1]

#: cycles that are known and accepted, each a frozenset of module names -> the reason; a cycle
#: found here that is not listed fails the test, and so does a listed one that is gone
KNOWN_CYCLES: dict[frozenset[str], str] = {}


def cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """The strongly connected components of more than one module (each holds a cycle), sorted;
    Tarjan's algorithm without recursion."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(graph.modules):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.find_modules_directly_imported_by(root))))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.find_modules_directly_imported_by(child)))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return sorted(found)


def _describe(graph: grimp.ImportGraph, component: list[str]) -> str:
    members = set(component)
    edges = [f"  {a} -> {b}" for a in component for b in sorted(graph.find_modules_directly_imported_by(a))
             if b in members]
    return "\n".join([", ".join(component), *edges])


def test_the_cycle_finder_finds_exactly_the_cycles_of_a_hand_made_graph():
    graph = grimp.ImportGraph()
    # a -> b -> c -> a is one cycle; d -> a hangs off it; e <-> f is a second; g -> g is not counted
    for importer, imported in [("a", "b"), ("b", "c"), ("c", "a"), ("d", "a"), ("e", "f"), ("f", "e"),
                               ("c", "g")]:
        graph.add_import(importer=importer, imported=imported)
    assert cycles(graph) == [["a", "b", "c"], ["e", "f"]]
    graph.remove_import(importer="c", imported="a")
    assert cycles(graph) == [["e", "f"]]


def test_type_only_and_deferred_imports_count(tmp_path, monkeypatch):
    pkg = tmp_path / "cyclepkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "first.py").write_text("from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n"
                                  "    from cyclepkg.second import B\n")
    (pkg / "second.py").write_text("class B:\n    pass\n\n\ndef late():\n    import cyclepkg.first\n\n"
                                   "    return cyclepkg.first\n")
    (pkg / "third.py").write_text("import cyclepkg.second\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    graph = grimp.build_graph("cyclepkg", include_external_packages=False, cache_dir=None)
    assert cycles(graph) == [["cyclepkg.first", "cyclepkg.second"]]
    sys.modules.pop("cyclepkg", None)


def test_no_import_cycle_among_the_packages_modules():
    assert Path(llftc_bench.__file__).resolve().parent == REPO / "llftc_bench", (
        f"llftc_bench is imported from {llftc_bench.__file__}, not this tree: put {REPO} first on PYTHONPATH")
    graph = grimp.build_graph("llftc_bench", include_external_packages=False, cache_dir=None)
    assert len(graph.modules) > 100, sorted(graph.modules)
    found = cycles(graph)
    unknown = [c for c in found if frozenset(c) not in KNOWN_CYCLES]
    assert not unknown, "import cycles (break each: move the shared part into a module both import):\n" + (
        "\n".join(_describe(graph, c) for c in unknown))
    gone = [sorted(c) for c in KNOWN_CYCLES if list(sorted(c)) not in found]
    assert not gone, f"known cycles no longer found, remove them from KNOWN_CYCLES: {gone}"
