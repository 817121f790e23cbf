"""Run logger: TorchRL's ``CSVLogger`` always, TorchRL's ``WandbLogger`` when asked.

Contract of :class:`RunLogger`:

- The run directory is ``out_dir / run_name``. CSV output there (TorchRL's layout plus
  ours): ``scalars/<name>.csv`` (lines ``step,value``; a ``/`` in a name makes a
  subfolder), ``<matrix name>.csv`` per :meth:`RunLogger.log_matrix` /
  :meth:`RunLogger.log_table`, ``summary.json`` (:meth:`RunLogger.log_summary`),
  ``config.json`` (:meth:`RunLogger.log_config`).
- wandb: ``wandb_mode`` is ``"disabled"`` (wandb is never imported), ``"offline"``
  (the default: a local offline run, nothing goes to the network; sync later with
  ``wandb sync``) or ``"online"``. wandb writes under ``$WANDB_DIR`` when it is set,
  else under the run directory.
- wandb never stops a run: a missing package, a failed or timed-out ``wandb.init``
  (no API key, unreachable server) or a later failed wandb call prints ONE line on
  stderr saying so, sets :attr:`RunLogger.wandb_error`, and the run goes on with CSV
  only. ``wandb.init`` waits at most ``init_timeout`` seconds.
- Values that are not finite (NaN, inf) are written to JSON as ``null`` (strict JSON).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from torchrl.record.loggers import CSVLogger

from llftc_bench.outputs.wandb_link import WANDB_ID_FILE, WandbLink

__all__ = ["RunLogger", "WANDB_ID_FILE", "WANDB_MODES"]

WANDB_MODES = ("disabled", "offline", "online")
"""Accepted values of ``wandb_mode``."""


def _json_safe(value: Any) -> Any:
    """Nested dicts/lists with non-finite floats mapped to ``None`` and numpy/torch
    scalars to Python numbers; anything else unknown becomes its ``str``."""
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    if hasattr(value, "item") and callable(value.item):  # numpy / torch scalar
        try:
            value = value.item()
        except (ValueError, RuntimeError):
            return str(value)
        return _json_safe(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "tolist"):
        return _json_safe(value.tolist())
    return str(value)


def episode_scalars(record: Mapping[str, Any]) -> dict[str, float]:
    """The scalars of one episode record (the ``episodes`` entries of ``results.json``).

    Names are ``<phase>/<policy>/<key>`` (parts that the record lacks are left out), e.g.
    ``train/pi/actions``, ``test/llftc/success``, ``test/llftc/chosen_by/pi_theta``.
    Every number is kept (booleans as 0/1, one level of nested dicts flattened with
    ``/``); strings, ``None`` and non-finite numbers are skipped, as are ``phase`` and
    ``policy`` themselves (they are in the name).
    """
    prefix = "/".join(str(record[k]) for k in ("phase", "policy") if isinstance(record.get(k), str) and record[k])
    out: dict[str, float] = {}

    def put(name: str, v: Any) -> None:
        if isinstance(v, bool):
            out[name] = float(v)
        elif isinstance(v, (int, float)) and math.isfinite(float(v)):
            out[name] = float(v)

    for key, v in record.items():
        if key in ("phase", "policy"):
            continue
        if isinstance(v, Mapping):
            for sub, sv in v.items():
                put(f"{key}/{sub}", sv)
        else:
            put(key, v)
    return {(f"{prefix}/{k}" if prefix else k): v for k, v in out.items()}


def _check_args(wandb_mode: str, run_name: str) -> None:
    if wandb_mode not in WANDB_MODES:
        raise ValueError(
            f"wandb_mode = {wandb_mode!r}; expected one of {', '.join(WANDB_MODES)}. "
            f"Fix: pass 'offline' (local, no network), 'online' (needs a wandb API key) or 'disabled'."
        )
    if not run_name or "/" in run_name or "\\" in run_name:
        raise ValueError(
            f"run_name = {run_name!r}; expected a non-empty folder name without path separators. "
            f"Fix: pass e.g. 'gem-cyclic-s0-ab12cd34ef56' and put the parent folder in out_dir."
        )


class RunLogger:
    """Logs one run to CSV (always) and wandb (``wandb_mode`` offline/online).

    Args:
        out_dir: parent folder of run directories (e.g. ``runs``).
        run_name: the run's name; the run directory is ``out_dir / run_name``.
        config: the run's configuration (nested dict), logged at construction.
        wandb_mode: ``"disabled"``, ``"offline"`` (default) or ``"online"``.
        project: the wandb project (``--wandb-project``).
        entity: the wandb entity (user or team, ``--wandb-entity``); None: wandb's default.
        group: the wandb group (the CLI passes the config hash: replicates group together).
        tags: wandb tags (the CLI passes method, protocol and ``o<task order id>``).
        init_timeout: seconds ``wandb.init`` may take before the run goes on without wandb.

    The wandb run id is kept in ``<run dir>/wandb_id`` (:data:`WANDB_ID_FILE`): the first
    logger of a run folder draws one and writes it, a later one (a resumed run) reads it and
    passes it with ``resume="allow"``, so a resumed run continues the same wandb run.
    """

    def __init__(
        self,
        out_dir: Path,
        run_name: str,
        config: dict,
        wandb_mode: str = "offline",
        project: str = "llftc_bench",
        *,
        entity: str | None = None,
        group: str | None = None,
        tags: Sequence[str] = (),
        init_timeout: float = 30.0,
    ) -> None:
        _check_args(wandb_mode, run_name)
        self.out_dir = Path(out_dir)
        self.run_name = run_name
        self.run_dir = self.out_dir / run_name
        self.wandb_mode = wandb_mode
        self._summary: dict[str, Any] = {}
        self._closed = False
        self._csv = CSVLogger(exp_name=run_name, log_dir=str(self.out_dir))
        self._link = WandbLink(wandb_mode, run_name, self.run_dir)
        if wandb_mode != "disabled":
            self._link.start(project, _json_safe(config), init_timeout,
                             dict(entity=entity, group=group, tags=[str(t) for t in tags] or None))
        self.log_config(config)

    # ------------------------------------------------------------------ wandb (outputs/wandb_link)

    @property
    def wandb_active(self) -> bool:
        """Whether values still go to wandb."""
        return self._link.active

    @property
    def wandb_error(self) -> str | None:
        """Why wandb is off for this run (None while it works or when it was disabled)."""
        return self._link.error

    def wandb_id(self) -> str:
        """This run folder's wandb run id: read from :data:`WANDB_ID_FILE`, or drawn and written there."""
        return self._link.run_id()

    @property
    def wandb_run_dir(self) -> Path | None:
        """The wandb run's local folder (``.../wandb/offline-run-...``), None when wandb is off."""
        return self._link.run_folder

    def _to_wandb(self, what: str, fn) -> None:
        self._link.send(what, fn)

    # ------------------------------------------------------------------ API

    def log_scalars(self, values: Mapping[str, float], step: int) -> None:
        """Log each ``name -> number`` at ``step`` (CSV: ``scalars/<name>.csv``; wandb: one
        ``log`` call). Non-finite values are skipped on wandb and written as ``nan`` in CSV."""
        clean: dict[str, float] = {}
        for name, v in values.items():
            try:
                clean[str(name)] = float(v)
            except (TypeError, ValueError) as err:
                raise ValueError(
                    f"log_scalars: {name} = {v!r} is not a number; expected a float per name. "
                    f"Fix: log strings with log_config or log_summary."
                ) from err
        for name, v in clean.items():
            self._csv.log_scalar(name, v, step=int(step))
        finite = {k: v for k, v in clean.items() if math.isfinite(v)}
        if finite:
            self._to_wandb("wandb log failed", lambda wb: wb.log_metrics(finite, step=int(step)))

    def log_episode(self, record: Mapping[str, Any], step: int) -> None:
        """Log the scalars of one episode record (see :func:`episode_scalars`) at ``step``."""
        self.log_scalars(episode_scalars(record), step)

    def log_table(self, name: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> Path:
        """A table: CSV ``<run dir>/<name>.csv`` (header + rows), wandb a ``wandb.Table``.
        Returns the CSV path."""
        import csv

        columns = [str(c) for c in columns]
        for i, row in enumerate(rows):
            if len(row) != len(columns):
                raise ValueError(
                    f"log_table({name!r}): row {i} has {len(row)} cells but there are {len(columns)} columns "
                    f"({columns}). Fix: give every row one cell per column."
                )
        path = self.run_dir / f"{name}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(columns)
            for row in rows:
                w.writerow(["" if c is None else c for c in row])
        data = [[_json_safe(c) for c in row] for row in rows]

        def send(wb) -> None:
            table = self._link.module.Table(columns=columns, data=data)
            wb.experiment.log({name: table})

        self._to_wandb("wandb table log failed", send)
        return path

    def log_matrix(
        self,
        name: str,
        matrix: Sequence[Sequence[float]],
        row_labels: Sequence[str],
        col_labels: Sequence[str],
    ) -> Path:
        """A labelled matrix (e.g. the success matrix R): CSV ``<run dir>/<name>.csv`` whose
        first column holds the row labels and whose header holds ``"" + col_labels``;
        wandb a ``wandb.Table`` with columns ``["row", *col_labels]``. Returns the CSV path."""
        matrix = [list(r) for r in matrix]
        if len(matrix) != len(row_labels) or any(len(r) != len(col_labels) for r in matrix):
            shape = (len(matrix), sorted({len(r) for r in matrix}))
            raise ValueError(
                f"log_matrix({name!r}): matrix has {shape[0]} rows of lengths {shape[1]} but there are "
                f"{len(row_labels)} row labels and {len(col_labels)} column labels. "
                f"Fix: pass one row label per row and one column label per column."
            )
        rows = [
            [str(lbl), *[(None if v is None else float(v)) for v in r]]
            for lbl, r in zip(row_labels, matrix, strict=True)
        ]
        rows = [[c if not (isinstance(c, float) and not math.isfinite(c)) else None for c in r] for r in rows]
        return self.log_table(name, ["row", *[str(c) for c in col_labels]], rows)

    def log_media(self, images: Mapping[str, Path] = {}, videos: Mapping[str, Path] = {}) -> None:  # noqa: B006
        """Image files (``wandb.Image``) and video files (``wandb.Video``: mp4 or gif) under
        their names, to wandb only (the files stay where they are). Nothing when wandb is off."""
        def send(wb) -> None:
            w = self._link.module
            payload = {n: w.Image(str(p)) for n, p in images.items()}
            payload.update({n: w.Video(str(p), format=Path(p).suffix.lstrip(".")) for n, p in videos.items()})
            if payload:
                wb.experiment.log(payload)

        self._to_wandb("wandb media log failed", send)

    def log_summary(self, metrics: Mapping[str, Any]) -> None:
        """Final numbers of the run: wandb run summary; CSV ``summary.json`` (merged with
        earlier calls, non-finite as ``null``)."""
        safe = _json_safe(dict(metrics))
        self._summary.update(safe)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / "summary.json").write_text(json.dumps(self._summary, indent=2, sort_keys=True) + "\n")
        self._to_wandb("wandb summary update failed", lambda wb: wb.experiment.summary.update(safe))

    def log_config(self, config: Mapping[str, Any]) -> None:
        """The run's configuration: CSV ``config.json`` (non-finite as ``null``), wandb config."""
        safe = _json_safe(dict(config))
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / "config.json").write_text(json.dumps(safe, indent=2, sort_keys=True) + "\n")
        self._to_wandb(
            "wandb config update failed", lambda wb: wb.experiment.config.update(safe, allow_val_change=True)
        )

    def close(self) -> None:
        """Finish the wandb run and close the CSV files. Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        self._link.finish()
        for fh in list(self._csv.experiment.files.values()):
            fh.close()
        self._csv.experiment.files.clear()

    def __enter__(self) -> RunLogger:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
