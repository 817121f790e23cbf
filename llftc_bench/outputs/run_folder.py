"""The run folder ``<output>/<run>``: what a run writes there, and how a new run treats it.

A fresh run refuses a folder that already holds a run (:func:`existing_run`) unless
``--overwrite`` (:func:`clear_run` deletes exactly :data:`RUN_FILES` and :data:`RUN_DIRS`,
nothing else). A resumed run reads the results for its config (:func:`read_for_resume`)
and drops the CSV scalars logged after the last checkpoint (:func:`trim_scalars`), since
it logs those episodes again. ``run.lock`` (:mod:`llftc_bench.outputs.lock`) is never
deleted: removing a lock file another process may be opening would let two processes hold
two different locks.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from llftc_bench.protocol.results import ResultsError, RunResults, read_results, read_status

#: what a run folder holds (deleted by --overwrite; nothing else in the folder is touched)
RUN_FILES = ("checkpoint.pt", "checkpoint.pt.tmp", "results.json", "results.json.tmp", "summary.json", "config.json")
RUN_DIRS = ("scalars", "matrices", "videos", "texts", "wandb")


class RunFolderError(ValueError):
    """The run folder cannot be used as asked; the message says why and the fix."""


def read_for_resume(run_dir: Path) -> RunResults:
    """``run_dir/results.json``; :class:`RunFolderError` when it is missing or not a result file."""
    try:
        results = read_results(run_dir / "results.json")
    except FileNotFoundError:
        raise RunFolderError(f"{run_dir} holds no results.json: not a run folder (a run folder is <output>/<run>, "
                             "e.g. runs/gem-cyclic-s0-<hash>, as printed by the run)") from None
    except ResultsError as e:
        raise RunFolderError(f"{e}; restore it or start a new run") from None
    if not results.meta.config:
        raise RunFolderError(f"{run_dir / 'results.json'} has no 'config' mapping: not a result file of "
                             "llftc_bench.run")
    return results


def existing_run(run_dir: Path) -> str | None:
    """The status of the run ``run_dir`` already holds (``stopped`` when it has a checkpoint
    but no readable results), or None when it holds none."""
    status = read_status(run_dir)
    if status is None and not (run_dir / "checkpoint.pt").exists():
        return None
    return "stopped" if status in (None, "unreadable") else status


def clear_run(run_dir: Path) -> None:
    """Delete what an earlier run wrote into ``run_dir`` (``--overwrite``)."""
    for name in RUN_FILES:
        (run_dir / name).unlink(missing_ok=True)
    for name in RUN_DIRS:
        if (run_dir / name).is_dir():
            shutil.rmtree(run_dir / name)


def trim_scalars(run_dir: Path, steps_done: int) -> None:
    """Drop CSV scalar lines of steps at or after ``steps_done`` (episodes that ran after the
    last checkpoint of a stopped run): a resumed run logs them again."""
    for f in (run_dir / "scalars").rglob("*.csv"):
        lines = f.read_text().splitlines(keepends=True)
        keep = [ln for ln in lines if ln.split(",", 1)[0].strip().isdigit() and int(ln.split(",", 1)[0]) < steps_done]
        if len(keep) != len(lines):
            f.write_text("".join(keep))
