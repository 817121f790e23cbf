"""The package's layering holds: the import-linter contracts of ``pyproject.toml`` are kept.

The layers of the package docstring (``llftc_bench/__init__.py``) are checked by
``lint-imports`` rather than by reading: an import that runs from a layer to one above it,
or between independent modules of a layer, fails here and in ``make lint``. The command is
the one installed beside this interpreter (the ``dev`` extra), run in this tree with the
tree on ``PYTHONPATH``, so that a worktree's own package is analysed rather than the
checkout that was installed editable.
"""
from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

from conftest import repo_env

REPO = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def test_import_contracts_are_kept():
    assert LINT_IMPORTS.exists(), f"{LINT_IMPORTS} is missing: install the dev extra (pip install -e '.[dev]')"
    contracts = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
    proc = subprocess.run([str(LINT_IMPORTS), "--no-cache", "--no-logo"], cwd=REPO, env=repo_env(),
                          capture_output=True, text=True, timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"lint-imports exited {proc.returncode}:\n{out}"
    assert re.search(rf"Contracts: {len(contracts)} kept, 0 broken\.", out), out
