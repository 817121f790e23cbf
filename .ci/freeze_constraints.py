"""Write constraints.txt: the exact versions, in this venv, of llftc_bench's dependency closure.

usage: .venv/bin/python .ci/freeze_constraints.py [OUT]   (default: constraints.txt beside pyproject.toml)

Walks the requirements of pyproject.toml (the core and every extra) through the installed
packages' metadata, markers evaluated for this machine, and writes ``name==version`` for each
package reached (local labels such as ``+cpu`` dropped, so that the same file serves a CPU or
a CUDA build of torch). Run it after a change of the tested set, then run the tests.
"""
from __future__ import annotations

import sys
import tomllib
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]


def closure(reqs: list[Requirement], project: str) -> dict[str, str]:
    seen: dict[str, str] = {}
    done: set[tuple[str, frozenset]] = set()  # (package, extras) already walked
    todo = [(r, frozenset()) for r in reqs]
    while todo:
        req, extras = todo.pop()
        env_extras = extras or {""}
        if req.marker is not None and not any(req.marker.evaluate({"extra": e}) for e in env_extras):
            continue
        name = canonicalize_name(req.name)
        if name == project:  # a self-reference such as llftc_bench[wandb,video]
            todo += [(r, frozenset(req.extras)) for r in _project_reqs(req.extras)]
            continue
        try:
            dist = distribution(req.name)
        except PackageNotFoundError:
            sys.exit(f"freeze_constraints: {req} is required but not installed in {sys.prefix}; "
                     f"install the project with all extras first (make setup)")
        key = (name, frozenset(req.extras))
        if key in done:
            continue
        done.add(key)
        seen[name] = dist.version.split("+", 1)[0]
        todo += [(Requirement(r), frozenset(req.extras)) for r in dist.requires or []]
    return seen


def _project_reqs(extras) -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    out = [Requirement(r) for r in project["dependencies"]] if not extras else []
    for e in extras:
        out += [Requirement(r) for r in project["optional-dependencies"][e]]
    return out


def main() -> int:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = sorted(project["optional-dependencies"])
    pins = closure(_project_reqs([]) + _project_reqs(extras), canonicalize_name(project["name"]))
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "constraints.txt"
    lines = [
        "# The exact set the tests passed with: llftc_bench's dependencies with every extra",
        f"# ({', '.join(extras)}), Python {sys.version_info.major}.{sys.version_info.minor} on Linux.",
        "# Use: pip install -c constraints.txt 'llftc_bench[...]'   (make setup does)",
        "# Regenerate: .venv/bin/python .ci/freeze_constraints.py",
        *(f"{name}=={pins[name]}" for name in sorted(pins)),
    ]
    out.write_text("\n".join(lines) + "\n")
    print(f"{out}: {len(pins)} packages")
    return 0


if __name__ == "__main__":
    sys.exit(main())
