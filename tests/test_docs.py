"""The documentation: every relative link resolves, the README's first screen answers how to
install, run and find the results, its examples run, and no page tells a first-person story."""
from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^```.*?^```", re.S | re.M)
FIRST_PERSON = re.compile(r"\bI\b(?!/O)|\b[Ww]e\b|\b[Mm]y\b|\b[Oo]urs?\b|\b[Uu]s\b")
#: a quotation ("..." or “...”) within one paragraph: quoting a paper is not first person
QUOTE = re.compile(r"\"(?:[^\"\n]|\n(?![ \t]*\n))*\"|“[^”]*?”")


def documents() -> list[Path]:
    files = [README, REPO / "baselines" / "README.md", REPO / "CHANGELOG.md"]
    files += sorted((REPO / "docs").glob("*.md")) + sorted((REPO / "leaderboards").glob("**/README.md"))
    return [f for f in files if f.is_file()]


def prose(path: Path) -> str:
    """The Markdown of ``path`` without its fenced code blocks."""
    return FENCE.sub("", path.read_text())


def links(path: Path) -> list[str]:
    return LINK.findall(prose(path))


def broken_links(path: Path) -> list[str]:
    out = []
    for target in links(path):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # http(s), mailto: not checked here; an anchor of the same page
        if not (path.parent / target.split("#", 1)[0]).resolve().exists():
            out.append(f"{path.relative_to(REPO)}: {target}")
    return out


def test_the_checked_documents_are_there():
    names = {p.relative_to(REPO).as_posix() for p in documents()}
    assert {"README.md", "baselines/README.md", "docs/README.md", "docs/cli.md", "docs/suites.md",
            "leaderboards/README.md", "leaderboards/goals/README.md"} <= names
    assert len(links(README)) > 10


@pytest.mark.parametrize("path", documents(), ids=lambda p: p.relative_to(REPO).as_posix())
def test_every_relative_link_resolves(path):
    assert broken_links(path) == []


def test_a_broken_link_is_found(tmp_path, monkeypatch):
    page = REPO / "docs" / "a-page-that-is-not-there.md"
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: "[x](missing.md) [y](cli.md#flags) [z](paper.md)"
                        " [w](https://example.org/none) [v](#top)")
    assert broken_links(page) == ["docs/a-page-that-is-not-there.md: missing.md"]


def test_nothing_points_outside_the_repository():
    for path in documents():
        for target in links(path):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue
            assert (path.parent / target).resolve().is_relative_to(REPO), f"{path}: {target}"


def test_readme_first_screen_answers_install_run_and_results():
    lines = README.read_text().splitlines()
    assert len(lines) <= 250
    first = "\n".join(lines[:40])
    assert "make test" in first and "make run" in first  # the two commands
    assert "python -m llftc_bench.run --method gem" in first  # the default benchmark
    assert re.search(r"--suite \w+ --method \w+", first)  # a suite with another method
    assert "pip install" in first and "docs/installation.md" in first  # how to install
    assert "runs/<run>/" in first and "results.json" in first  # where the results are


def first_person(text: str) -> list[str]:
    """Each first-person word of ``text`` outside quotations, with 40 characters either side."""
    unquoted = QUOTE.sub(lambda m: re.sub(r"[^\n]", " ", m.group()), text)
    return [unquoted[max(0, m.start() - 40):m.end() + 40] for m in FIRST_PERSON.finditer(unquoted)]


def test_first_person_is_found_outside_quotations_only():
    assert first_person("I ran the sweep.") != []
    assert first_person("The sweep ran; our numbers moved.") != []
    assert first_person('the paper writes "we keep 300"') == []
    assert first_person('"we keep our budget of 300 memories across all\n  environments", it says') == []
    assert first_person('a "quote" and then we ran it') != []
    assert first_person('an open " quote\n\nthen we ran it') != []  # a quotation ends with its paragraph


def test_no_first_person_in_the_documentation():
    found = [f"{p.relative_to(REPO)}: {hit!r}" for p in documents() for hit in first_person(prose(p))]
    assert found == []


def _examples(path: Path, name: str) -> list[str]:
    return re.findall(rf"<!-- example: {name} -->\n```python\n(.*?)```", path.read_text(), re.S)


def test_the_new_method_examples_run(tmp_path, monkeypatch):
    """The README's and docs/methods.md's method: a module of the user's own whose Method trains on
    the current task's entries and the window - 1 tasks' before, loaded by module:Class with its
    own config section and built by make_method with a window from that section."""
    from llftc_bench.config import method_arguments, parse_cli
    from llftc_bench.llftc.buffer import SharedBuffer
    from llftc_bench.methods import METHODS, make_method

    codes = _examples(README, "mymethods.py") + _examples(REPO / "docs" / "methods.md", "mymethods.py")
    assert len(codes) == 2 and codes[0] == codes[1]
    (tmp_path / "mymethods.py").write_text(codes[0])
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        cfg = parse_cli(["--config", "configs/smoke.yaml", "--method", "mymethods:LastTwo", "--last_two.window", "2"])
        assert cfg.to_dict()["last_two"] == {"window": 2}
        net = torch.nn.Sequential(torch.nn.Linear(3, 16))
        method = make_method("mymethods:LastTwo", net, lr=0.01, steps=2, **method_arguments(cfg.last_two))
        buf = SharedBuffer(capacity=30, feature_dim=3)
        for task in range(3):
            ints = {k: torch.full((4,), v, dtype=torch.int64) for k, v in
                    (("action", task), ("object", -1), ("task", task), ("epoch", 0), ("episode", task))}
            buf.extend(TensorDict({"features": torch.rand(4, 3), "B": torch.zeros(4), **ints}, batch_size=[4]))
        assert sorted(set(method.train_entries(2, buf)["task"].tolist())) == [1, 2]
        assert sorted(set(method.train_entries(0, buf)["task"].tolist())) == [0]
        stats = method.update(2, buf)
        assert method.num_steps == 2 and stats["entries"] == 8.0 and stats["tasks"] == 2.0
    finally:
        METHODS.pop("mymethods:LastTwo", None)
        sys.modules.pop("mymethods", None)


def test_the_methods_table_is_the_commands_output():
    """docs/methods.md's methods table is generated from the registry (each class's reference and
    what it trains on), one row per shipped method."""
    from llftc_bench.methods import METHODS
    from llftc_bench.reports import catalog
    from llftc_bench.reports.summary import replace_block

    text = (REPO / "docs" / "methods.md").read_text()
    lines = catalog.methods_table()
    assert replace_block(text, lines, catalog.BEGIN, catalog.END) == text, (
        "docs/methods.md's methods table is stale: run python -m llftc_bench.cli.catalog --write docs/methods.md")
    assert sorted(line.split("`")[1] for line in lines[2:]) == sorted(METHODS)
    assert lines[2].startswith("| `gem` | Lopez-Paz and Ranzato, NeurIPS 2017") and lines[2].endswith(
        "| [`gem.py`](../llftc_bench/methods/gem.py) |")


def test_the_suites_tables_are_the_commands_output(tmp_path, monkeypatch):
    """README.md's and docs/suites.md's suites tables are generated from the presets (each one's
    description and settings), one row per shipped suite in the leaderboard order."""
    from llftc_bench.cli import suite_tables as suite_tables_cli
    from llftc_bench.reports import suite_tables
    from llftc_bench.reports.suites import leaderboard_suites
    from llftc_bench.reports.summary import replace_block

    for doc, begin, end, table in (("README.md", suite_tables.README_BEGIN, suite_tables.README_END,
                                    suite_tables.readme_table),
                                   ("docs/suites.md", suite_tables.DOCS_BEGIN, suite_tables.DOCS_END,
                                    suite_tables.docs_table)):
        text = (REPO / doc).read_text()
        lines = table()
        assert replace_block(text, lines, begin, end) == text, (
            f"{doc}'s suites table is stale: run python -m llftc_bench.cli.suite_tables --write {doc}")
        assert tuple(line.split("`")[1] for line in lines[2:]) == leaderboard_suites()
    goals = next(line for line in suite_tables.docs_table() if line.startswith("| `goals` |"))
    assert goals.startswith("| `goals` | `kitchen_fridge`: pickup_apple, pickup_mug, open_fridge, light_on, "
                            "mug_to_counter | `goal` | sequential, 40 epochs per task | 2000 per task | LIBERO-Goal")
    budget = next(line for line in suite_tables.docs_table() if line.startswith("| `budget` |"))
    assert "| sequential, 40 epochs per task | 300 shared |" in budget
    # a suite without a description is refused, naming its file and the fix
    monkeypatch.setattr(suite_tables, "preset_description", lambda path: None)
    with pytest.raises(ValueError, match=r"configs/suites/paper.yaml: description = None: expected one line"):
        suite_tables.readme_table()
    plain = tmp_path / "plain.md"
    plain.write_text("no markers\n")
    assert suite_tables_cli.main(["--write", str(plain)]) == 2
