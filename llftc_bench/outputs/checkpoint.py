"""A run's checkpoint: ``checkpoint.pt`` and ``results.json``, written together, atomically.

:class:`Checkpoints` is what the CLI passes as the trainer's ``on_checkpoint``:
:meth:`Checkpoints.save` writes the trainer's state dict (plus the config hash) to
``checkpoint.pt`` and the results so far (:func:`llftc_bench.protocol.results.assemble`)
to ``results.json``, each through a temporary file and a rename, so a kill never leaves a
half-written file. :meth:`Checkpoints.resume` loads the last checkpoint into the trainer
after checking it is of the same config.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

import torch

from llftc_bench.protocol.results import RunMeta, RunResults, assemble, write_results
from llftc_bench.protocol.trainer import Trainer

CHECKPOINT = "checkpoint.pt"
RESULTS = "results.json"


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """``write(tmp)`` then rename over ``path``: a kill never leaves a half-written file."""
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


class Checkpoints:
    """Saves and restores ``trainer`` in ``run_dir``; ``meta`` is the result file's fixed part."""

    def __init__(self, trainer: Trainer, run_dir: Path, meta: RunMeta):
        self.trainer, self.run_dir, self.meta = trainer, Path(run_dir), meta
        #: wall seconds of each save() of this process, and the last checkpoint's size in bytes
        self.times: list[float] = []
        self.bytes = 0
        #: steps done at the last checkpoint written or loaded (0: none yet)
        self.saved_cursor = 0

    @property
    def path(self) -> Path:
        return self.run_dir / CHECKPOINT

    @property
    def results_path(self) -> Path:
        return self.run_dir / RESULTS

    def results(self) -> RunResults:
        """The results of the trainer's steps so far."""
        return assemble(self.trainer, self.meta)

    def save(self) -> None:
        """Write ``checkpoint.pt`` and ``results.json`` (each atomically) for the steps done."""
        t0 = time.perf_counter()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        state = {**self.trainer.state_dict(), "config_hash": self.meta.config_hash}
        atomic_write(self.path, lambda p: torch.save(state, p))
        write_results(self.results_path, self.results())
        self.times.append(time.perf_counter() - t0)
        self.bytes = self.path.stat().st_size
        self.saved_cursor = self.trainer.cursor

    def resume(self) -> None:
        """Load the last checkpoint of ``run_dir`` into the trainer; its next ``run`` continues there.

        FileNotFoundError without a checkpoint; ValueError when it is of another config."""
        state = torch.load(self.path, weights_only=False)
        if (state.get("config_hash") != self.meta.config_hash
                or state.get("schedule_len") != len(self.trainer.schedule)):
            raise ValueError(f"{self.run_dir}: its checkpoint is of config {state.get('config_hash')}, this run's "
                             f"config is {self.meta.config_hash}; resume with the same config "
                             f"(see {self.results_path}: 'config') or start a new run")
        self.trainer.load_state_dict(state)
        self.saved_cursor = self.trainer.cursor
