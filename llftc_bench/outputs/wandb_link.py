"""One run's connection to wandb, which never stops the run (the contract of
:class:`~llftc_bench.outputs.loggers.RunLogger`).

:class:`WandbLink` starts TorchRL's ``WandbLogger`` (importing wandb only then), sends each
call through :meth:`WandbLink.send`, and on any failure switches itself off with one line on
stderr, keeping why in :attr:`WandbLink.error`; the CSV side of the logger goes on.
"""
from __future__ import annotations

import os
import secrets
import sys
from pathlib import Path

WANDB_ID_FILE = "wandb_id"
"""The file of a run folder that holds its wandb run id (see :class:`~llftc_bench.outputs.loggers.RunLogger`)."""


class WandbLink:
    """The wandb side of one run folder ``run_dir`` (``mode`` offline or online)."""

    def __init__(self, mode: str, run_name: str, run_dir: Path):
        self.mode, self.run_name, self.run_dir = mode, run_name, run_dir
        #: why wandb is off for this run (None while it works or when it was disabled)
        self.error: str | None = None
        self.logger = None  # torchrl WandbLogger, None when off
        self.module = None  # the wandb module, once imported

    @property
    def active(self) -> bool:
        return self.logger is not None

    def off(self, what: str, err: BaseException | str) -> None:
        """Switch wandb off with one line on stderr; CSV goes on."""
        reason = f"{type(err).__name__}: {err}" if isinstance(err, BaseException) else str(err)
        reason = " ".join(reason.split())  # one line, whatever the exception text holds
        self.error = f"{what}: {reason}"
        print(
            f"[llftc_bench] wandb ({self.mode}) is off for run {self.run_name!r}, "
            f"logging to CSV only in {self.run_dir} ({self.error})",
            file=sys.stderr,
            flush=True,
        )
        wb, self.logger = self.logger, None
        if wb is not None:
            try:
                wb.experiment.finish(exit_code=1)
            except Exception:  # noqa: BLE001 - already reporting a wandb failure
                pass

    def run_id(self) -> str:
        """This run folder's wandb run id: read from :data:`WANDB_ID_FILE`, or drawn and written there."""
        path = self.run_dir / WANDB_ID_FILE
        if path.is_file() and path.read_text().strip():
            return path.read_text().strip()
        run_id = secrets.token_hex(6)  # 12 lowercase hex characters: a valid wandb run id
        self.run_dir.mkdir(parents=True, exist_ok=True)
        path.write_text(run_id + "\n")
        return run_id

    def start(self, project: str, config: dict, init_timeout: float, extra: dict) -> None:
        """``wandb.init`` through TorchRL's ``WandbLogger`` (``config``: JSON-safe), waiting at
        most ``init_timeout`` seconds; ``extra``: entity, group, tags (None entries left out)."""
        try:
            import wandb  # noqa: F401 - imported here only: "disabled" never imports it
            from torchrl.record.loggers import WandbLogger
        except ImportError as err:
            self.off("the wandb package could not be imported (pip install 'llftc_bench[wandb]')", err)
            return
        self.module = wandb
        save_dir = os.environ.get("WANDB_DIR") or str(self.run_dir)
        previous_mode = os.environ.get("WANDB_MODE")
        try:
            settings = wandb.Settings(init_timeout=float(init_timeout), console="off", disable_git=True)
            self.logger = WandbLogger(
                exp_name=self.run_name,
                id=self.run_id(),  # torchrl passes resume="allow": the same id continues the run
                offline=self.mode == "offline",
                save_dir=save_dir,
                project=project,
                mode=self.mode,
                settings=settings,
                config=config,
                # results.json records the versions that matter; the full package list is noise.
                log_env_packages=False,
                **{k: v for k, v in extra.items() if v is not None},
            )
        except BaseException as err:  # noqa: BLE001 - wandb must never stop a run
            if isinstance(err, KeyboardInterrupt):
                raise
            self.off("wandb.init failed", err)
        finally:
            # torchrl's WandbLogger sets WANDB_MODE=dryrun process-wide when offline; undo it
            # so that a later online logger in the same process is not silently offline.
            if previous_mode is None:
                os.environ.pop("WANDB_MODE", None)
            else:
                os.environ["WANDB_MODE"] = previous_mode

    def send(self, what: str, fn) -> None:
        """``fn(WandbLogger)``; a failure switches wandb off (``what`` names the call)."""
        if self.logger is None:
            return
        try:
            fn(self.logger)
        except Exception as err:  # noqa: BLE001 - wandb must never stop a run
            self.off(what, err)

    @property
    def run_folder(self) -> Path | None:
        """The wandb run's local folder (``.../wandb/offline-run-...``), None when wandb is off."""
        if self.logger is None:
            return None
        return Path(self.logger.experiment.dir).parent

    def finish(self) -> None:
        """Finish the wandb run (a failure is reported like any other)."""
        wb, self.logger = self.logger, None
        if wb is not None:
            try:
                wb.experiment.finish()
            except Exception as err:  # noqa: BLE001 - wandb must never stop a run
                self.off("wandb finish failed", err)


__all__ = ["WANDB_ID_FILE", "WandbLink"]
