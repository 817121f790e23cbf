"""Driving a sweep: what to do with each run given its folder (:func:`plan`) and launching the runs
at most ``workers`` at once (:func:`drive`), for ``python -m llftc_bench.compare`` and
``python -m llftc_bench.tune``. The rules (skip, fresh, resume, restart; what counts as done) are
:mod:`llftc_bench.cli.compare`'s module doc.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from llftc_bench.experiments.launchers import log_tail
from llftc_bench.experiments.runs import EXIT_NONFINITE
from llftc_bench.experiments.sweep import RunSpec
from llftc_bench.protocol.results import DIVERGED, read_status

__all__ = ["Job", "drive", "plan"]


@dataclass(frozen=True)
class Job:
    """What to do with one run: ``action`` is skip, fresh, resume or restart; ``command``
    the full command line (empty for skip); ``run_dir`` and ``log`` where it writes."""

    spec: RunSpec
    action: str
    command: tuple[str, ...]
    run_dir: Path
    log: Path


def plan(spec: RunSpec, output: Path, python: str = sys.executable) -> Job:
    """What to do with ``spec`` given the state of ``output/spec.name`` (see the module doc)."""
    run_dir = output / spec.name
    base = [python, "-m", "llftc_bench.run", *spec.args, "--output", str(output), "--run-name", spec.name]
    status = read_status(run_dir)
    if status in ("finished", DIVERGED):
        action, extra = "skip", None
    elif (run_dir / "checkpoint.pt").exists():
        action, extra = "resume", ["--resume", str(run_dir)]
    elif status is not None:
        action, extra = "restart", ["--overwrite"]
    else:
        action, extra = "fresh", []
    command = () if extra is None else tuple(base + extra)
    return Job(spec, action, command, run_dir, run_dir / "log.txt")


def drive(launcher: Any, jobs: list[Job], workers: int, say: Callable[[str], None]) -> list[Job]:
    """Launch ``jobs`` at most ``workers`` at a time; one progress line per change. Returns
    the failed jobs (each reported with its log's tail as it fails)."""
    queue = list(jobs)
    running: dict[Any, Job] = {}
    done, failed = 0, []
    cwd = str(Path.cwd())

    def line(event: str) -> None:
        say(f"[{done}/{len(jobs)} done | {len(running)} running | {len(failed)} failed | {len(queue)} queued] {event}")

    def start_next() -> None:
        job = queue.pop(0)
        running[launcher.start(job, cwd)] = job
        line(f"start {job.action:7s} {job.spec.name}")

    while queue and len(running) < workers:
        start_next()
    while running:
        for handle, rc, secs, why in launcher.wait(list(running)):
            job = running.pop(handle)
            status = read_status(job.run_dir)
            if rc == 0 and status == "finished":
                done += 1
                line(f"done    {job.spec.name} ({secs:.1f} s)")
            elif rc == EXIT_NONFINITE and status == DIVERGED:
                done += 1
                line(f"done    {job.spec.name}: diverged after {secs:.1f} s (counted, not averaged); log {job.log}")
            else:
                # exit 0 without a finished result happens too (a resume from a checkpoint of the
                # last step whose results.json still said running); it is not a result
                failed.append(job)
                why_not = f"exit status {rc}" if rc != 0 else f"exit status 0 but results.json status {status!r}"
                line(f"FAILED  {job.spec.name}: {why_not} after {secs:.1f} s; log {job.log}")
                say("    | " + (why or log_tail(job.log)).replace("\n", "\n    | "))
                if job.action == "resume":
                    say(
                        f"    a failed resume fails again on the next sweep: fix it, or remove {job.run_dir} "
                        "to start the run afresh"
                    )
            if queue:
                start_next()
    return failed
