"""The suites tables of README.md and docs/suites.md, from the suites' presets: one row per suite; the
command that writes them is :mod:`llftc_bench.cli.suite_tables`.
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from llftc_bench.config.presets import load_preset, preset_description, suite_preset
from llftc_bench.reports.suites import leaderboard_suites
from llftc_bench.reports.summary import replace_block

README_BEGIN = "<!-- suite descriptions: python -m llftc_bench.cli.suite_tables --write README.md -->"
README_END = "<!-- end of suite descriptions -->"
DOCS_BEGIN = "<!-- suites table: python -m llftc_bench.cli.suite_tables --write docs/suites.md -->"
DOCS_END = "<!-- end of suites table -->"


def description(name: str) -> str:
    """Suite ``name``'s one-line ``description:``; ValueError naming the file when it has none."""
    text = preset_description(suite_preset(name))
    if not isinstance(text, str) or not text.strip() or "\n" in text.strip():
        raise ValueError(f"configs/suites/{name}.yaml: description = {text!r}: expected one line saying what the "
                         "suite tests (its row in the suites tables), e.g. description: domain-incremental learning")
    return text.strip()


def _tasks(scenes: Sequence[str], tasks: Sequence[str]) -> str:
    """``scene: task, task; scene: task``: each scene by its file stem, its consecutive tasks after it."""
    groups: list[tuple[str, list[str]]] = []
    for scene, task in zip(scenes, tasks, strict=True):
        stem = Path(scene).stem
        if groups and groups[-1][0] == stem:
            groups[-1][1].append(task)
        else:
            groups.append((stem, [task]))
    return "; ".join(f"`{s}`: " + ", ".join(ts) for s, ts in groups)


def readme_table() -> list[str]:
    """README.md's table: suite and what it tests."""
    return ["| suite | what it tests |", "| --- | --- |"] + [
        f"| `{name}` | {description(name)} |" for name in leaderboard_suites()]


def docs_table() -> list[str]:
    """docs/suites.md's table: suite, tasks, observation, protocol, memory and what it tests."""
    lines = ["| suite | tasks (scene: goal tasks, in training order) | observation (`policy.features`) | protocol "
             "| memory | what it tests |", "| --- | --- | --- | --- | --- | --- |"]
    for name in leaderboard_suites():
        cfg = load_preset(suite_preset(name))
        epochs = f"{cfg.epochs} epochs" + (" per task" if cfg.protocol == "sequential" else "")
        memory = f"{cfg.buffer.capacity} per task" if cfg.buffer.per_task else f"{cfg.buffer.capacity} shared"
        lines.append(f"| `{name}` | {_tasks(cfg.scenes, cfg.tasks)} | `{cfg.policy.features}` | {cfg.protocol}, "
                     f"{epochs} | {memory} | {description(name)} |")
    return lines


def write(path: Path) -> int:
    """Replace every suites table block ``path`` holds; the number replaced (ValueError for none)."""
    text = path.read_text()
    blocks = [(b, e, f) for b, e, f in ((README_BEGIN, README_END, readme_table), (DOCS_BEGIN, DOCS_END, docs_table))
              if b in text]
    if not blocks:
        raise ValueError(f"no suites table block: expected the marker line {README_BEGIN!r} or {DOCS_BEGIN!r}, "
                         "each with its end marker, where the table goes")
    for begin, end, table in blocks:
        text = replace_block(text, table(), begin, end)
    path.write_text(text)
    return len(blocks)
