"""A run's checkpoint: ``checkpoint.pt`` and ``results.json``, written together, atomically;
read back as plain data only.

:class:`Checkpoints` is what the CLI passes as the trainer's ``on_checkpoint``:
:meth:`Checkpoints.save` writes the trainer's state dict (plus the config hash and a format
mark) to ``checkpoint.pt`` and the results so far (:func:`llftc_bench.protocol.assemble.assemble`)
to ``results.json``: both go to temporary files first, and only when both are complete are
they renamed over the old ones, so a kill never leaves a half-written file and a failed
write (a full disk) leaves the previous checkpoint as it was, removes the temporary files
and raises :class:`CheckpointWriteError` naming the file. :meth:`Checkpoints.resume` loads
a checkpoint into the trainer.

The checkpoint's archive is built in memory by ``torch.save`` and written to disk with
Python's file I/O: torch's zip writer does not raise the failed ``write`` of a full disk
but a ``RuntimeError`` about a position mismatch when it closes the archive, with no errno
and no file name; Python's ``write`` raises ``OSError`` with both, which the CLI turns into
exit status 4. The cost is one copy of the archive in memory while it is written.

Reading (:func:`read_checkpoint`) trusts nothing in the file: a checkpoint holds only
tensors and plain data (dicts, lists, numbers, strings, None), and it is loaded with
``torch.load(weights_only=True)``, which refuses any other pickled object without running
it. An empty, truncated, crafted or foreign file, or one of another config, raises
:class:`CheckpointError` naming the file and what is wrong; nothing is written then.
"""
from __future__ import annotations

import io
import os
import pickle
import re
import time
import zipfile
from collections import OrderedDict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from llftc_bench.protocol.assemble import assemble
from llftc_bench.protocol.results import RunMeta, RunResults, results_text

if TYPE_CHECKING:  # reading a checkpoint (a resume's checks) needs torch, not the trainer's simulator
    from llftc_bench.protocol.trainer import Trainer

CHECKPOINT = "checkpoint.pt"
RESULTS = "results.json"
#: the format mark of a checkpoint written by this module (``format`` key)
FORMAT = "llftc_bench checkpoint 1"
#: the keys of a checkpoint (the trainer's state dict, the config hash) and their types
KEYS = {"cursor": int, "episodes": list, "train_episode": int, "method": (dict, type(None)), "buffer": dict,
        "method_stats": dict, "wall_time": (float, int), "random_actor": (dict, type(None)), "schedule_len": int,
        "config_hash": str}
#: keys that checkpoints of earlier versions may lack (checked for their type when present)
OPTIONAL = ("method_stats", "wall_time", "random_actor")
#: what a refused checkpoint's message ends with
FIX = ("Fix: resume only run folders you wrote or trust; to start this run afresh, delete its checkpoint.pt "
       "and run the same command with --overwrite instead of --resume")


class CheckpointError(ValueError):
    """A ``checkpoint.pt`` that cannot be resumed; the message names the file, what is wrong and the fix."""


class CheckpointWriteError(OSError):
    """Writing a checkpoint failed (full disk, I/O error); the previous checkpoint is untouched.
    ``filename`` is the file that was being written (``checkpoint.pt`` or ``results.json``),
    ``strerror`` the system's reason."""


def _plain(x: Any, where: str) -> None:
    """Raise CheckpointError unless ``x`` is tensors and plain data all the way down."""
    if x is None or type(x) in (bool, int, float, str) or isinstance(x, torch.Tensor):
        return
    if type(x) in (dict, OrderedDict):  # state_dict()s of torch modules are OrderedDicts
        for k, v in x.items():
            if type(k) not in (str, int):
                raise ValueError(f"{where} has a key of type {type(k).__name__}")
            _plain(v, f"{where}.{k}")
        return
    if type(x) in (list, tuple):
        for i, v in enumerate(x):
            _plain(v, f"{where}[{i}]")
        return
    raise ValueError(f"{where} is a {type(x).__module__}.{type(x).__qualname__}, not plain data")


def read_checkpoint(path: Path | str, config_hash: str | None = None) -> dict[str, Any]:
    """The state dict in ``path``, checked; CheckpointError when it is not a checkpoint of
    llftc_bench (or, with ``config_hash``, not one of that config). Reads only."""
    path = Path(path)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise CheckpointError(f"{path} does not exist: the run stopped before its first checkpoint. Fix: start "
                              "the run afresh (the same command with --overwrite instead of --resume)") from None
    if size == 0:
        raise CheckpointError(f"{path} is empty (0 bytes): not a checkpoint. {FIX}")
    if not path.is_file() or not zipfile.is_zipfile(path):
        raise CheckpointError(f"{path} ({size} bytes) is truncated or not a checkpoint written by llftc_bench "
                              f"(not a torch.save archive). {FIX}")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:
        what = re.search(r"GLOBAL (\S+)", str(e))
        raise CheckpointError(
            f"{path} refused: it holds a pickled object "
            f"({'of ' + what.group(1) if what else 'of a class'} that is not plain data); such an object could run "
            f"code when loaded, so it was not loaded and nothing of it ran. A checkpoint of llftc_bench holds only "
            f"tensors, dicts, lists, numbers and strings. {FIX}") from None
    except (RuntimeError, OSError, EOFError, ValueError, KeyError, AttributeError, ImportError) as e:
        raise CheckpointError(f"{path} ({size} bytes) cannot be read as a checkpoint ({type(e).__name__}: "
                              f"{str(e).splitlines()[0][:200] if str(e) else 'truncated'}). {FIX}") from None
    if not isinstance(state, dict):
        raise CheckpointError(f"{path} holds a {type(state).__name__}, not a checkpoint of llftc_bench (a dict "
                              f"with {sorted(KEYS)}). {FIX}")
    missing = sorted(k for k in KEYS if k not in state and k not in OPTIONAL)
    wrong = sorted(k for k, t in KEYS.items() if k in state and not isinstance(state[k], t)
                   or (t is int and isinstance(state.get(k), bool)))
    if missing or wrong or state.get("format", FORMAT) != FORMAT:
        raise CheckpointError(
            f"{path} is not a checkpoint of llftc_bench: "
            + "; ".join(([f"lacks {missing}"] if missing else []) + ([f"wrong type of {wrong}"] if wrong else [])
                        + ([f"format {state.get('format')!r}, expected {FORMAT!r}"]
                           if state.get("format", FORMAT) != FORMAT else []))
            + f". {FIX}")
    try:
        _plain(state, "checkpoint")
    except ValueError as e:
        raise CheckpointError(f"{path} is not a checkpoint of llftc_bench: {e}. {FIX}") from None
    if not 0 <= state["cursor"] <= state["schedule_len"] or len(state["episodes"]) != state["cursor"]:
        raise CheckpointError(f"{path} is inconsistent: cursor {state['cursor']}, {len(state['episodes'])} "
                              f"episode records, a schedule of {state['schedule_len']} steps. {FIX}")
    if config_hash is not None and state["config_hash"] != config_hash:
        raise CheckpointError(f"{path} is a checkpoint of config {state['config_hash']}, but the folder's "
                              f"results.json is of config {config_hash}: the two files are not of one run. {FIX}")
    return state


class Checkpoints:
    """Saves and restores a run's trainer in ``run_dir``; ``meta`` is the result file's fixed part.
    :meth:`save` is the trainer's ``on_checkpoint`` hook."""

    def __init__(self, run_dir: Path, meta: RunMeta):
        self.run_dir, self.meta = Path(run_dir), meta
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

    def results(self, trainer: Trainer) -> RunResults:
        """The results of ``trainer``'s steps so far."""
        return assemble(trainer.progress(), self.meta)

    def save(self, trainer: Trainer) -> None:
        """Write ``checkpoint.pt`` and ``results.json`` for ``trainer``'s steps done.

        Both are written to ``.tmp`` files first, then renamed (checkpoint first): a failed
        write removes the temporary files and raises :class:`CheckpointWriteError`, leaving
        the previous checkpoint (and results) as they were."""
        t0 = time.perf_counter()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        state = {**trainer.state_dict(), "config_hash": self.meta.config_hash, "format": FORMAT}
        archive = io.BytesIO()
        torch.save(state, archive)  # in memory: see the module docstring
        text = results_text(self.results(trainer))
        tmp_ckpt = self.path.with_name(CHECKPOINT + ".tmp")
        tmp_res = self.results_path.with_name(RESULTS + ".tmp")
        writing = self.path
        try:
            with open(tmp_ckpt, "wb") as f:
                f.write(archive.getbuffer())
            writing = self.results_path
            tmp_res.write_text(text)
            writing = self.path
            os.replace(tmp_ckpt, self.path)
            self.saved_cursor = trainer.cursor  # (results.json may now lag one checkpoint: resume reads both)
            writing = self.results_path
            os.replace(tmp_res, self.results_path)
        except OSError as e:
            for tmp in (tmp_ckpt, tmp_res):
                try:
                    tmp.unlink(missing_ok=True)
                except OSError:
                    pass
            raise CheckpointWriteError(e.errno, e.strerror or str(e), str(writing)) from e
        self.times.append(time.perf_counter() - t0)
        self.bytes = self.path.stat().st_size
        self.saved_cursor = trainer.cursor

    def resume(self, trainer: Trainer, state: dict[str, Any] | None = None) -> None:
        """Load ``state`` (default: :func:`read_checkpoint` of ``run_dir``) into ``trainer``;
        its next ``run`` continues there. :class:`CheckpointError` when it does not fit."""
        if state is None:
            state = read_checkpoint(self.path)
        if state["config_hash"] != self.meta.config_hash or state["schedule_len"] != len(trainer.schedule):
            raise CheckpointError(f"{self.path} is a checkpoint of config {state['config_hash']} "
                                  f"({state['schedule_len']} steps); this run's config is {self.meta.config_hash} "
                                  f"({len(trainer.schedule)} steps): resume with the same config "
                                  f"(see {self.results_path}: 'config') or start a new run")
        try:
            trainer.load_state_dict(state)
        except (KeyError, TypeError, ValueError, RuntimeError, IndexError, AttributeError) as e:
            raise CheckpointError(f"{self.path} does not fit this run ({type(e).__name__}: "
                                  f"{str(e).splitlines()[0][:300] if str(e) else e!r}). {FIX}") from None
        self.saved_cursor = trainer.cursor
