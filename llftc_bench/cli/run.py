"""``python -m llftc_bench.run --method gem``: one benchmark run.

Builds every object from the validated config (:mod:`llftc_bench.config`; presets in
``configs/``; :func:`~llftc_bench.cli.build.build`), runs the trainer's schedule with a
progress bar, writes
``<output>/<run>/results.json`` (and a checkpoint after every ``checkpoint_every``
episodes), logs to CSV and wandb (:class:`~llftc_bench.outputs.loggers.RunLogger`: every episode's
scalars, each test policy's success and action matrices as tables, the final metrics as the
summary, the config), and prints the paper's Tables 2 and 3 for the run
(:mod:`~llftc_bench.reports.report`).

- ``--resume runs/<run>`` continues a run that was stopped (Ctrl-C, SIGTERM, killed) with
  the config recorded in its ``results.json``; flags that would change the config hash (or
  the seed) are refused. A finished run is not overwritten without ``--overwrite``.
- Ctrl-C or SIGTERM: the episode in progress finishes, a checkpoint is written, and the
  command to resume is printed; a second Ctrl-C stops at once (the last checkpoint stays).
- ``--video``: the main test policy's episodes as MP4s from the head camera in
  ``runs/<run>/videos/`` (CPU rendering; off by default, then no camera is built).

- A run folder is written by one process at a time: a run holds an exclusive lock on
  ``<run folder>/run.lock`` (:mod:`llftc_bench.outputs.lock`; released by the kernel even
  when the run is SIGKILLed); a second run or resume into a held folder is refused.
- ``--resume`` trusts nothing in the folder: ``results.json`` is read as JSON and its
  config validated like a preset; ``checkpoint.pt`` is loaded with
  ``torch.load(weights_only=True)`` and checked (:func:`~llftc_bench.outputs.checkpoint.read_checkpoint`);
  a crafted, truncated or foreign file is refused before anything is written.

- A run whose training diverges stops: a step's loss that is NaN/inf or above
  ``policy.max_loss`` (default 1e6; docs/reliability.md), or a NaN/inf gradient. Its
  ``results.json`` says status ``diverged``, holds every step done before it and a
  ``divergence`` entry (task, scene, update, step, loss, bound), and its last checkpoint is
  kept; a ``--resume`` of it is refused (it would repeat the same step with the same numbers).

Exit status: 0 done; 2 bad input (config values, scene or goal-task files, the output
path, the resume folder and its files, a resume of a diverged run, a folder in use by
another live run, CPU pins not in effect because torch or numpy chose its kernels before
``import llftc_bench``), reported before the first episode, every problem at once; 3 training
diverged (the line names the task, the update and the loss; results.json status
``diverged``, the last good checkpoint kept); 4 a write to the run folder failed (full
disk, I/O error, read-only filesystem), reported in one line naming the file: the previous
checkpoint is kept, resume once the disk has room; 128 + the signal number (130 Ctrl-C,
143 SIGTERM) when stopped by a signal.
"""
from __future__ import annotations

import errno
import math
import signal
import sys
from pathlib import Path

from llftc_bench import pins
from llftc_bench.cli.build import RunParts, build, recorded_config
from llftc_bench.config import Config, ConfigError, config_hash, parse_cli
from llftc_bench.experiments.runs import EXIT_NONFINITE, run_name  # EXIT_NONFINITE: training diverged
from llftc_bench.protocol.results import DIVERGED

EXIT_USAGE = 2
EXIT_WRITE_FAILED = 4
#: errors of a write that failed for want of room or a working disk (exit status 4)
WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS)

__all__ = ["DIVERGED", "EXIT_NONFINITE", "EXIT_USAGE", "EXIT_WRITE_FAILED", "RunParts", "UsageError", "build", "check_pins",
           "check_resume", "main", "run_name"]


class UsageError(Exception):
    """Bad input found before the first episode; ``main`` prints it and exits with status 2."""


def _resume_arg(argv: list[str]) -> str | None:
    """The value of ``--resume`` in ``argv`` (None when absent); parse_cli checks it again."""
    for i, a in enumerate(argv):
        if a == "--resume" and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith("--resume="):
            return a.split("=", 1)[1]
    return None


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def check_resume(stored, base: Config, cfg: Config, run_dir: Path) -> None:
    """Refuse (UsageError) a resume whose flags change the config hash or the seed
    (``stored``: the resumed run's :class:`~llftc_bench.protocol.results.RunResults`)."""
    want, got = stored.meta.config_hash, config_hash(cfg)
    if got == want and cfg.seed == stored.meta.seed:
        return
    a, b = _flat(base.to_dict()), _flat(recorded_config(cfg))
    changed = [f"{k} {a.get(k)!r} -> {b.get(k)!r}" for k in b if a.get(k) != b.get(k)]
    what = "; ".join(changed) if changed else (
        f"none of its values, but this version of llftc_bench hashes them to {got} "
        f"(the run was made at commit {stored.meta.git_commit})")
    raise UsageError(f"--resume {run_dir}: that folder holds a run of config {want} (seed {stored.meta.seed}); "
                     f"these flags make config {got} (seed {cfg.seed}), changing {what}. A resume folder from "
                     f"another config cannot continue: run `python -m llftc_bench.run --resume {run_dir}` with "
                     "no other flags (it reads the config from results.json), or drop --resume for a new run")


def main(argv: list[str] | None = None) -> int:
    """The CLI; returns the exit status (see the module docstring)."""
    try:
        return _main(list(sys.argv[1:] if argv is None else argv))
    except UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("\ninterrupted before the first episode; nothing was saved", file=sys.stderr)
        return 128 + signal.SIGINT


def _prepare(argv: list[str]) -> tuple[Config, Path, object, dict | None]:
    """The config, the run folder, (resuming) the stored results and the checkpoint's state;
    UsageError on bad input. Reads only: nothing in any folder is written. The trainer's
    modules (TorchRL, SAPIEN, ManiSkill: seconds to import) are not imported here, and a
    checkpoint is read with torch alone, so that bad input is refused in a fraction of a
    second (a bad checkpoint in about one)."""
    from llftc_bench.outputs.run_folder import RunFolderError, existing_run, read_for_resume

    stored = base = state = None
    resume = _resume_arg(argv)
    if resume is not None and Path(resume).is_dir():  # not a folder: parse_cli reports it with the rest
        try:
            stored = read_for_resume(Path(resume))
            base = Config.from_dict(stored.meta.config, source=str(Path(resume) / "results.json"))
        except RunFolderError as e:
            raise UsageError(str(e)) from None
        except ConfigError as e:
            raise UsageError(f"cannot resume {resume}: {e}") from None
        if stored.status == DIVERGED:
            d = stored.divergence or {}
            raise UsageError(f"--resume {resume}: that run diverged (task {d.get('task')} = {d.get('scene')}, update "
                             f"{d.get('update')}, loss {d.get('loss')} above the bound {d.get('bound')}); a resume "
                             "would repeat the same step with the same numbers. Fix: start a new run with a lower "
                             "--policy.lr or the method's penalty weight (or --overwrite to run this config again)")
    try:
        cfg = parse_cli(argv, base=base)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    if cfg.resume:
        run_dir = Path(cfg.resume)
        check_resume(stored, base, cfg, run_dir)
        from llftc_bench.outputs.checkpoint import CheckpointError, read_checkpoint

        try:
            state = read_checkpoint(run_dir / "checkpoint.pt", stored.meta.config_hash)
        except CheckpointError as e:
            raise UsageError(f"cannot resume {run_dir}: {e}") from None
    else:
        run_dir = Path(cfg.output) / run_name(cfg)
        if run_dir.exists() and not run_dir.is_dir():
            raise UsageError(f"{run_dir} is a file, not a run folder; pass another --output or --run-name")
        status = existing_run(run_dir)
        if status is not None and not cfg.overwrite:
            raise UsageError(f"{run_dir} already holds a {status} run; pass --overwrite to replace it"
                             + (f", or --resume {run_dir} to continue it" if status not in ("finished", DIVERGED)
                              else ""))
    return cfg, run_dir.resolve(), stored, state


def _lock(run_dir: Path):
    """The run folder's lock, held (the folder made when missing); UsageError when busy."""
    from llftc_bench.outputs.lock import FolderBusy, RunLock

    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        lock = RunLock(run_dir)
        lock.acquire()
    except FolderBusy as e:
        raise UsageError(str(e)) from None
    except OSError as e:
        raise UsageError(f"cannot use the run folder {run_dir}: {e.strerror or e}"
                         f"{': ' + str(e.filename) if e.filename else ''}. Fix: pass an --output you can write "
                         "to") from None
    return lock


def _write_failed(e: OSError) -> bool:
    from llftc_bench.outputs.checkpoint import CheckpointWriteError

    return isinstance(e, CheckpointWriteError) or e.errno in WRITE_ERRNOS


def _diverged(e, cfg: Config, trainer, ckpt, results_path: Path) -> int:
    """A diverged run (``e``: the method's DivergedError): results.json with status
    ``diverged`` and the steps done before it, the last checkpoint kept, one line; exit 3."""
    import dataclasses

    from llftc_bench.methods import NonFiniteLossError
    from llftc_bench.protocol.results import write_results

    scene = trainer.slots[e.task].scene
    loss = "NaN/inf" if not math.isfinite(e.loss) else f"{e.loss:.4g}"
    if isinstance(e, NonFiniteLossError):
        what = "is not finite" if not math.isfinite(e.loss) else "is finite but the gradient is not"
    else:
        what = f"is above policy.max_loss = {e.bound:.4g}"
    episode = trainer.train_episode  # the diverging training episode (its counter moves on only after the update)
    divergence = {"task": e.task, "scene": scene, "train_episode": episode, "update": e.update, "step": e.step, "loss": e.loss,
                  "bound": e.bound, "steps_done": trainer.cursor, "message": str(e)}
    results = dataclasses.replace(ckpt.results(trainer), status=DIVERGED, divergence=divergence)
    try:
        write_results(results_path, results)
        kept = f"{results_path} says status {DIVERGED!r} ({trainer.cursor} steps done)"
    except OSError as w:
        kept = f"writing {results_path} failed ({w.strerror or w})"
    saved = f"checkpoint {ckpt.path} ({ckpt.saved_cursor} steps) kept" if ckpt.saved_cursor else "no checkpoint yet"
    print(f"error: training diverged: method {cfg.method!r}, task {e.task} = {scene}, training episode {episode}, "
          f"update {e.update} (step {e.step} of {cfg.policy.steps}): loss {loss} {what}; {kept}, {saved}. Fix: lower --policy.lr (now "
          f"{cfg.policy.lr}) or the method's penalty weight and start a new run", file=sys.stderr)
    return EXIT_NONFINITE


def check_pins() -> None:
    """Refuse (UsageError) a run whose CPU pins are not in effect: torch, OpenBLAS or numpy chose
    its kernels before ``import llftc_bench`` set them (a script that imported torch and ran it
    first, under another ``ATEN_CPU_CAPABILITY``). Refused rather than recorded, because such a
    run computes other bits under the same config hash, and a leaderboard row averages the files
    of one hash as repeats of one computation; importing llftc_bench first, or
    ``LLFTC_BENCH_NO_PINS=1`` (an unpinned run, recorded as such), is the fix."""
    problems = pins.conflicts()
    if problems:
        raise UsageError(f"the CPU pins of llftc_bench.pins are not in effect: {'; '.join(problems)} (chosen "
                         "before llftc_bench was imported). Fix: import llftc_bench before torch and numpy, or "
                         f"set {pins.OFF}=1 to run unpinned (results.json records it under platform)")


def _main(argv: list[str]) -> int:
    check_pins()  # before anything is read or written
    _, run_dir, _, _ = _prepare(argv)  # bad input is refused before the folder is touched
    lock = _lock(run_dir)
    try:
        return _locked(argv, lock)
    finally:
        lock.release()


def _locked(argv: list[str], lock) -> int:
    """The run, its folder's lock held: the checks again (the folder may have changed while
    it was not locked), then the trainer."""
    from llftc_bench.outputs.run_folder import clear_run, trim_scalars

    cfg, run_dir, stored, state = _prepare(argv)
    if cfg.resume and stored.finished and state["cursor"] == state["schedule_len"]:
        from llftc_bench.reports.report import tables

        print(f"{run_dir} is a finished run; nothing to resume (pass --overwrite without --resume "
              "to run it again)", file=sys.stderr)
        print(tables(stored))
        return 0
    if not cfg.resume and cfg.overwrite:
        clear_run(run_dir)
    elif not cfg.resume:
        trim_scalars(run_dir, 0)  # CSV lines of a run killed before its first checkpoint (the logger appends)
    results_path = run_dir / "results.json"

    from tqdm import tqdm

    from llftc_bench.methods import DivergedError
    from llftc_bench.outputs.loggers import RunLogger
    from llftc_bench.protocol.trainer import RunInterrupted
    from llftc_bench.reports.report import log_media, log_results, matrix_rows, tables, wandb_identity

    # no bar when stderr is not a terminal (sweeps write it to log files)
    bar = tqdm(total=1, unit="episode", dynamic_ncols=True, file=sys.stderr, disable=None)
    logger = None

    def on_episode(rec, done: int, total: int) -> None:
        logger.log_episode(rec.to_json(), step=done - 1)
        bar.total = total
        bar.n = done
        bar.set_postfix_str(f"{rec.phase} {rec.scene} {rec.policy} "
                            f"{'ok' if rec.success else 'fail'} {rec.actions}a", refresh=False)
        bar.refresh()

    parts = build(cfg, run_dir, on_episode)
    trainer, ckpt, meta = parts.trainer, parts.checkpoints, parts.meta
    handlers = {}
    try:
        if cfg.resume:
            try:
                ckpt.resume(trainer, state)
            except ValueError as e:
                raise UsageError(f"cannot resume {run_dir}: {e}") from None
            if trainer.finished:  # the last step's checkpoint, its results file one step behind
                print(f"{run_dir}: every step is in its checkpoint; writing the results file",
                      file=sys.stderr)
            lock.claim()
            trim_scalars(run_dir, trainer.cursor)
        else:
            lock.claim()
        logger = RunLogger(run_dir.parent, run_dir.name, {**meta.config, "config_hash": meta.config_hash,
                                                           "git_commit": meta.git_commit}, wandb_mode=cfg.wandb,
                           **wandb_identity(cfg, meta.config_hash))
        bar.n = trainer.cursor
        resume_cmd = f"python -m llftc_bench.run --resume {run_dir}"

        def on_signal(signum, frame):
            name = signal.Signals(signum).name
            if trainer.stop_requested:
                raise KeyboardInterrupt
            trainer.request_stop(name)
            print(f"\n{name}: finishing the episode in progress, then writing a checkpoint "
                  "(Ctrl-C again stops at once, keeping the last checkpoint)", file=sys.stderr, flush=True)

        for sig in (signal.SIGINT, signal.SIGTERM):
            handlers[sig] = signal.signal(sig, on_signal)
        try:
            trainer.run()
        except RunInterrupted as e:
            bar.close()
            print(f"\n{e}; checkpoint written to {ckpt.path}. Resume with:\n  {resume_cmd}", file=sys.stderr)
            return 128 + int(getattr(signal, trainer.stop_requested or "SIGINT", signal.SIGINT))
        except KeyboardInterrupt:
            bar.close()
            print(f"\nstopped at once; the last checkpoint ({ckpt.saved_cursor} of {len(trainer.schedule)} "
                  f"steps) is kept. Resume with:\n  {resume_cmd}", file=sys.stderr)
            return 128 + signal.SIGINT
        except DivergedError as e:
            bar.close()
            return _diverged(e, cfg, trainer, ckpt, results_path)
        except OSError as e:
            if not _write_failed(e):
                raise
            bar.close()
            total = len(trainer.schedule)
            what = f"writing {e.filename}" if e.filename else f"a write to the run folder {run_dir}"
            kept = (f"the last checkpoint, {ckpt.path}, holds {ckpt.saved_cursor} of {total} steps and is intact. "
                    f"Fix: free space (or fix the disk), then resume with `{resume_cmd}`" if ckpt.saved_cursor else
                    "no checkpoint had been written yet. Fix: free space (or fix the disk), then start the run "
                    "again with --overwrite")
            print(f"error: {what} failed after step {trainer.cursor} of {total}: {e.strerror or e}. "
                  f"The run stopped; {kept}", file=sys.stderr)
            return EXIT_WRITE_FAILED
        results = ckpt.results(trainer)
        log_results(logger, results, matrix_rows(len(trainer.slots), trainer.schedule))
        log_media(logger, run_dir)
    finally:
        for sig, h in handlers.items():
            signal.signal(sig, h)
        for env in parts.envs:
            env.close()
        if logger is not None:
            try:
                logger.close()
            except OSError as e:  # a full disk: the logs' last lines are lost, the checkpoint is not
                if not _write_failed(e):
                    raise
                print(f"warning: closing the logs failed: {e}", file=sys.stderr)
    bar.close()
    print(tables(results))
    times = ckpt.times
    print(f"\nresults: {results_path}  ({results.wall_time_s:.0f} s, peak {results.peak_rss_mb:.0f} MB)")
    if times:
        print(f"checkpoints: {len(times)} written, {1000 * sum(times) / len(times):.1f} ms each on average "
              f"(max {1000 * max(times):.1f} ms; checkpoint.pt + results.json), checkpoint.pt "
              f"{ckpt.bytes / 1024:.0f} KiB, results.json {results_path.stat().st_size / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
