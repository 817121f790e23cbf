"""A run's results as typed records, and THE one reader and writer of ``results.json``.

Records: :class:`EpisodeRecord` (one episode), :class:`PolicyResults` (one test policy's
success and action matrices), :class:`RunMeta` (the fixed part: config, versions, ...) and
:class:`RunResults` (everything a result file holds); :mod:`llftc_bench.protocol.assemble`
builds them from a run's episodes so far.

File format (``schema`` :data:`SCHEMA`; rows become strings only here, see
:class:`~llftc_bench.protocol.schedule.TestRow`): the :class:`RunMeta` keys (``platform``: the
CPU pins in effect, :mod:`llftc_bench.pins`), then
``status`` (``running``, ``finished``, or ``diverged``: training stopped at a loss that is
NaN/inf or above ``policy.max_loss``, the steps before it kept; such a file also has
``divergence``: task, scene, train_episode, update, step, loss, bound, steps_done, message), ``progress``, ``episodes``, ``matrices`` (the
main test policy's rows 0..T), ``policies`` (per policy: ``success``, ``actions`` and one
``{success, actions}`` entry per later row, ``final`` always), ``metrics`` (the main
policy's), ``metrics_by_policy``, ``cycle_metrics``, ``wall_time_s``, ``peak_rss_mb``,
``method_stats``, ``buffer_stats`` (per task id: ``offered``, the pairs offered to the
shared buffer over the run, and ``kept``, its entries of that task at the end; the memory
binds where kept < offered). Non-finite numbers are written as ``null``. Schema 1 has the same layout
(only the number differs); :func:`read_results` reads both, and tolerates missing optional
keys (a file written by hand or by an older version).
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from llftc_bench.protocol.schedule import TestRow

#: the result-file format written by this version (2: written through this module; 1: before it)
#: the ``status`` of a run stopped because its training loss was NaN/inf or above ``policy.max_loss``
DIVERGED = "diverged"
SCHEMA = 2
#: the formats :func:`read_results` reads
READABLE_SCHEMAS = (1, 2)
#: keys every result file must have
REQUIRED = ("method", "protocol", "config_hash", "seed", "status")

Row = list[float | None]
Matrix = list[Row]


class ResultsError(ValueError):
    """A ``results.json`` that cannot be read: the message names the file and the fix."""


def json_safe(x: Any) -> Any:
    """Nested dicts/lists with non-finite floats as None and numpy scalars as Python numbers."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_safe(v) for v in x]
    if isinstance(x, np.floating | np.integer):
        return json_safe(x.item())
    return x


@dataclass
class EpisodeRecord:
    """One episode: where (task, scene), when (``epoch`` of a training episode, ``row`` of a
    test episode), by which policy, with which seed, and what happened. ``loss`` and
    ``buffer_size`` (after the update) are set for training episodes only."""

    task: int
    scene: str
    phase: str  # "train" or "test"
    policy: str
    seed: int | None
    success: bool
    actions: int | None
    failed_actions: int | None = None
    chosen_by: dict[str, int] = field(default_factory=dict)
    wall_time: float | None = None
    reason: str = ""
    epoch: int | None = None
    row: TestRow | None = None
    loss: float | None = None
    buffer_size: int | None = None

    def to_json(self) -> dict[str, Any]:
        """The record as a dict, in the file's key order (non-finite numbers kept: see :func:`json_safe`)."""
        out = {"task": self.task, "scene": self.scene, "epoch": self.epoch, "phase": self.phase,
               "policy": self.policy, "after_task": None if self.row is None else self.row.key, "seed": self.seed,
               "success": self.success, "actions": self.actions, "failed_actions": self.failed_actions,
               "chosen_by": self.chosen_by, "wall_time": self.wall_time, "reason": self.reason}
        if self.phase == "train":
            out.update(loss=self.loss, buffer_size=self.buffer_size)
        return out

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> EpisodeRecord:
        row = d.get("after_task")
        loss = d.get("loss")
        return cls(task=int(d.get("task", -1)), scene=str(d.get("scene") or ""), phase=str(d.get("phase")),
                   policy=str(d.get("policy")), seed=d.get("seed"), success=bool(d.get("success")),
                   actions=d.get("actions"), failed_actions=d.get("failed_actions"),
                   chosen_by=dict(d.get("chosen_by") or {}), wall_time=d.get("wall_time"),
                   reason=str(d.get("reason") or ""), epoch=d.get("epoch"),
                   row=None if row is None else TestRow.from_key(row),
                   loss=math.nan if loss is None and "loss" in d else loss, buffer_size=d.get("buffer_size"))


@dataclass
class PolicyResults:
    """One test policy's (T+1, T) success and action matrices (rows 0..T of the first pass,
    None where not tested yet) and its later rows (``c<e>.<k>``, ``final``) in test order."""

    success: Matrix
    actions: Matrix
    later: dict[TestRow, tuple[Row, Row]] = field(default_factory=dict)
    #: per tested row, per task: ``{n, successes, wilson: [low, high]}`` (None: not tested)
    samples: dict[TestRow, list[dict[str, Any] | None]] = field(default_factory=dict)

    def row(self, row: TestRow) -> tuple[Row, Row]:
        """(success, actions) of ``row``."""
        if row.first_pass:
            return self.success[row.after], self.actions[row.after]
        return self.later[row]

    @property
    def final(self) -> tuple[Row, Row]:
        """(success, actions) after all training."""
        return self.later[TestRow.after_all_training()]

    def to_json(self) -> dict[str, Any]:
        return {"success": self.success, "actions": self.actions,
                **{r.key: {"success": s, "actions": a} for r, (s, a) in self.later.items()},
                "samples": {r.key: c for r, c in self.samples.items()}}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> PolicyResults:
        later = {TestRow.from_key(k): (v["success"], v["actions"]) for k, v in d.items()
                 if k not in ("success", "actions", "samples")}
        samples = {TestRow.from_key(k): v for k, v in (d.get("samples") or {}).items()}
        return cls(d.get("success") or [], d.get("actions") or [], later, samples)


@dataclass
class RunMeta:
    """The fixed part of a result file: what was run, with which code."""

    run: str
    method: str
    protocol: str
    seed: int
    task_order: list[str]
    tasks: list[str]
    config: dict[str, Any]
    config_hash: str
    git_commit: str = "unknown"
    versions: dict[str, str] = field(default_factory=dict)
    #: the CPU pins and what the numeric libraries chose (:func:`llftc_bench.pins.record`); empty in older files
    platform: dict[str, Any] = field(default_factory=dict)
    schema: int = SCHEMA

    def slots(self) -> list[str]:
        """The (scene, task) slots in training order, each ``scene:task``: a task order is the
        order of the pairs, not of the scenes alone (the goals suite has one scene, five tasks);
        without ``tasks`` (schema 1), the scenes."""
        if len(self.tasks) != len(self.task_order):
            return list(self.task_order)
        return [f"{s}:{t}" for s, t in zip(self.task_order, self.tasks, strict=True)]

    def slot_names(self) -> list[str]:
        """A display name per slot: the scene where scenes differ (the paper's five rooms),
        else the task where tasks differ (the goals suite's one kitchen), else :meth:`slots`."""
        if len(set(self.task_order)) == len(self.task_order) or len(self.tasks) != len(self.task_order):
            return list(self.task_order)
        if len(set(self.tasks)) == len(self.tasks):
            return list(self.tasks)
        return self.slots()

    def to_json(self) -> dict[str, Any]:
        return {"schema": self.schema, "run": self.run, "method": self.method, "protocol": self.protocol,
                "seed": self.seed, "task_order": self.task_order, "tasks": self.tasks, "config": self.config,
                "config_hash": self.config_hash, "git_commit": self.git_commit, "versions": self.versions,
                **({"platform": self.platform} if self.platform else {})}


@dataclass
class RunResults:
    """Everything a ``results.json`` holds (see the module docstring); ``path`` is where it
    was read from (None for results made in this process)."""

    meta: RunMeta
    status: str
    steps_done: int
    steps_total: int
    episodes: list[EpisodeRecord]
    matrices: dict[str, Matrix]
    policies: dict[str, PolicyResults]
    metrics: dict[str, Any]
    metrics_by_policy: dict[str, dict[str, Any]]
    cycle_metrics: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    wall_time_s: float | None = None
    peak_rss_mb: float | None = None
    method_stats: dict[str, float] = field(default_factory=dict)
    #: the shared buffer per task id: ``offered`` (pairs offered over the run), ``kept`` (entries held at the end)
    buffer_stats: dict[str, list[int]] = field(default_factory=dict)
    #: a diverged run's where and how (task, scene, train_episode, update, step, loss, bound, steps_done, message); None otherwise
    divergence: dict[str, Any] | None = None
    #: the main test policy (schema 2: pi_theta for a learning rule; older files: llftc)
    main: str | None = None
    test_episodes: int | None = None  # per cell
    curve: list[dict[str, Any]] = field(default_factory=list)
    libero: dict[str, Any] = field(default_factory=dict)
    combined: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None

    @property
    def finished(self) -> bool:
        return self.status == "finished"

    @property
    def main_policy(self) -> str | None:
        """The policy of ``matrices`` and ``metrics``: the file's ``main_policy``; a file
        without one (before the test protocol of pi_theta first): llftc when tested, else the only one."""
        if self.main is not None:
            return self.main
        return "llftc" if "llftc" in self.policies else next(iter(self.policies), None)

    def to_json(self) -> dict[str, Any]:
        """The file's JSON (strict: non-finite numbers as null)."""
        return json_safe({
            **self.meta.to_json(), "status": self.status,
            "progress": {"steps_done": self.steps_done, "steps_total": self.steps_total},
            "episodes": [e.to_json() for e in self.episodes], "matrices": self.matrices,
            "policies": {p: m.to_json() for p, m in self.policies.items()}, "metrics": self.metrics,
            "metrics_by_policy": self.metrics_by_policy, "cycle_metrics": self.cycle_metrics,
            "main_policy": self.main, "test_episodes": self.test_episodes, "curve": self.curve,
            "libero": self.libero, "combined": self.combined,
            "wall_time_s": self.wall_time_s, "peak_rss_mb": self.peak_rss_mb, "method_stats": self.method_stats,
            "buffer_stats": self.buffer_stats,
            **({"divergence": self.divergence} if self.divergence is not None else {})})

    @classmethod
    def from_json(cls, d: Any, source: str = "results") -> RunResults:
        """Parse a result file's JSON (schema 1 or 2); :class:`ResultsError` names ``source``."""
        if not isinstance(d, dict):
            raise ResultsError(f"{source}: expected a JSON object (a results.json), got a {type(d).__name__}: it "
                               f"has no 'config' mapping nor the keys {list(REQUIRED)} of a result file")
        missing = [k for k in REQUIRED if k not in d] + (["metrics"] if d.get("status") == "finished"
                                                          and "metrics" not in d else [])
        if missing:
            raise ResultsError(f"{source}: lacks {missing}; expected the results.json schema written by the "
                               "trainer. Fix: re-run, or remove the file")
        schema = d.get("schema", 1)
        if schema not in READABLE_SCHEMAS:
            raise ResultsError(f"{source}: schema {schema!r}; this version reads schemas {list(READABLE_SCHEMAS)}. "
                               "Fix: read it with the llftc_bench version that wrote it")
        try:
            meta = RunMeta(run=str(d.get("run", "")), method=str(d["method"]), protocol=str(d["protocol"]),
                           seed=int(d["seed"]), task_order=list(d.get("task_order") or []),
                           tasks=list(d.get("tasks") or []), config=dict(d.get("config") or {}),
                           config_hash=str(d["config_hash"]), git_commit=str(d.get("git_commit") or "unknown"),
                           versions=dict(d.get("versions") or {}), platform=dict(d.get("platform") or {}),
                           schema=schema)
            progress = d.get("progress") or {}
            matrices = d.get("matrices") or {}
            return cls(
                meta=meta, status=str(d["status"]), steps_done=int(progress.get("steps_done", 0)),
                steps_total=int(progress.get("steps_total", 0)),
                episodes=[EpisodeRecord.from_json(e) for e in d.get("episodes") or []],
                matrices={"success": matrices.get("success") or [], "actions": matrices.get("actions") or []},
                policies={p: PolicyResults.from_json(m) for p, m in (d.get("policies") or {}).items()},
                metrics=dict(d.get("metrics") or {}), metrics_by_policy=dict(d.get("metrics_by_policy") or {}),
                cycle_metrics=dict(d.get("cycle_metrics") or {}), wall_time_s=d.get("wall_time_s"),
                peak_rss_mb=d.get("peak_rss_mb"), method_stats=dict(d.get("method_stats") or {}),
                buffer_stats={k: list(v) for k, v in (d.get("buffer_stats") or {}).items()},
                main=d.get("main_policy"), test_episodes=d.get("test_episodes"), curve=list(d.get("curve") or []),
                libero=dict(d.get("libero") or {}), combined=dict(d.get("combined") or {}),
                divergence=dict(d["divergence"]) if d.get("divergence") is not None else None)
        except (TypeError, ValueError, KeyError, AttributeError, RecursionError) as e:
            raise ResultsError(f"{source}: not a result file of llftc_bench.run ({type(e).__name__}: "
                               f"{str(e)[:200]})") from None


def read_results(path: Path | str) -> RunResults:
    """Read ``path`` (a ``results.json``, or a run folder holding one).

    Raises FileNotFoundError naming the path when it is missing, :class:`ResultsError` when
    it is not valid JSON or not a result file.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "results.json"
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path} does not exist; expected a run folder holding results.json "
                                "(e.g. runs/gem-cyclic-s0-<hash>, as printed by the run)") from None
    except OSError as e:
        raise ResultsError(f"{path}: could not be read ({e}). Fix: re-run or remove this result file") from None
    try:
        raw = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ResultsError(f"{path} is not valid JSON ({e}). Fix: re-run or remove this result file, or wait "
                           "until the trainer has written it") from None
    except RecursionError:
        raise ResultsError(f"{path} nests too deep to be a result file. Fix: re-run or remove it") from None
    results = RunResults.from_json(raw, source=str(path))
    results.path = path
    return results


def read_status(run_dir: Path) -> str | None:
    """The ``status`` of ``run_dir/results.json``; None without one, ``unreadable`` when it
    is not a readable result file."""
    path = Path(run_dir) / "results.json"
    if not path.exists():
        return None
    try:
        raw = json.loads(path.read_text())
        return str(raw["status"]) if isinstance(raw, dict) and "status" in raw else "unreadable"
    except (OSError, ValueError, RecursionError):
        return "unreadable"


def results_text(results: RunResults) -> str:
    """The text of ``results``' file (what :func:`write_results` writes)."""
    return json.dumps(results.to_json(), indent=1)


def write_results(path: Path, results: RunResults) -> None:
    """Write ``results`` to ``path`` atomically (a temporary file, then a rename).

    A failed write (a full disk) removes the temporary file, leaves the previous file as it
    was and raises OSError naming ``path`` (a failed ``write`` names no file of its own), so
    that the CLI reports it with exit status 4."""
    text = results_text(results)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as e:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        raise OSError(e.errno, e.strerror or str(e), str(path)) from e


__all__ = ["DIVERGED", "EpisodeRecord", "Matrix", "PolicyResults", "READABLE_SCHEMAS", "ResultsError", "Row", "RunMeta", "RunResults",
           "SCHEMA", "json_safe", "read_results", "read_status", "results_text", "write_results"]
