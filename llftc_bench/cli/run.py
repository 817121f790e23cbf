"""``python -m llftc_bench.run --method gem``: one benchmark run.

Builds every object from the validated config (``llftc_bench/config.py``; presets in
``configs/``), runs the trainer's schedule with a progress bar, writes
``<output>/<run>/results.json`` (and a checkpoint after every ``checkpoint_every``
episodes), logs to CSV and wandb (:class:`~llftc_bench.outputs.loggers.RunLogger`: every episode's
scalars, each test policy's success and action matrices as tables, the final metrics as the
summary, the config), and prints the paper's Tables 2 and 3 for the run.

- ``--resume runs/<run>`` continues a run that was stopped (Ctrl-C, SIGTERM, killed) with
  the config recorded in its ``results.json``; flags that would change the config hash (or
  the seed) are refused. A finished run is not overwritten without ``--overwrite``.
- Ctrl-C or SIGTERM: the episode in progress finishes, a checkpoint is written, and the
  command to resume is printed; a second Ctrl-C stops at once (the last checkpoint stays).
- ``--video``: the main test policy's episodes as MP4s from the head camera in
  ``runs/<run>/videos/`` (CPU rendering; off by default, then no camera is built).

Exit status: 0 done; 2 bad input (config values, scene or goal-task files, the resume
folder), reported before the first episode, every problem at once; 3 a NaN/inf loss or
gradient stopped training (the last good checkpoint is kept); 128 + the signal number
(130 Ctrl-C, 143 SIGTERM) when stopped by a signal.
"""
from __future__ import annotations

import dataclasses
import json
import platform
import random
import shutil
import signal
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from llftc_bench.config import Config, ConfigError, config_hash, order_id, parse_cli
from llftc_bench.resources import SOURCE_ROOT

REPO = SOURCE_ROOT  # the clone llftc_bench runs from; None when installed from a wheel (commit "unknown")
EXIT_USAGE = 2
EXIT_NONFINITE = 3
#: what a run folder holds (deleted by --overwrite; nothing else in the folder is touched)
RUN_FILES = ("checkpoint.pt", "checkpoint.pt.tmp", "results.json", "results.json.tmp", "summary.json", "config.json")
RUN_DIRS = ("scalars", "matrices", "videos", "texts", "wandb")


class UsageError(Exception):
    """Bad input found before the first episode; ``main`` prints it and exits with status 2."""


def git_commit() -> str:
    if REPO is None:  # not a clone: the git repository around site-packages (if any) is not this code's
        return "unknown"
    try:
        out = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "") if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("llftc_bench", "torch", "torchrl", "tensordict", "mani_skill", "sapien", "numpy", "quadprog"):
        try:
            out[pkg] = version(pkg.replace("_", "-") if pkg == "mani_skill" else pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def recorded_config(cfg: Config) -> dict:
    """The config a result file records: without ``resume`` and ``overwrite``, which say
    how this process started, not what the run is (a resumed run records what a fresh one does)."""
    return dataclasses.replace(cfg, resume=None, overwrite=False).to_dict()


def run_name(cfg: Config) -> str:
    """``<method>-<protocol>-s<seed>-<config hash>-o<task order id>`` unless ``--run-name``."""
    return cfg.run_name or f"{cfg.method}-{cfg.protocol}-s{cfg.seed}-{config_hash(cfg)}-o{order_id(cfg)}"


def build(cfg: Config, run_dir: Path, on_episode=None):
    """Every object of a run, from its config (the only place a whole Config is read)."""
    import numpy as np
    import torch

    from llftc_bench.env.llftc_env import LLfTCEnv
    from llftc_bench.llftc.buffer import SharedBuffer
    from llftc_bench.llftc.features import feature_dim
    from llftc_bench.llftc.initial_policy import INITIAL_POLICIES
    from llftc_bench.llftc.policy_net import PolicyNet
    from llftc_bench.methods import make_method
    from llftc_bench.protocol.trainer import TaskSlot, Trainer

    # one seed for everything (each episode also reseeds its scene and its own generators)
    random.seed(cfg.seed)
    np.random.seed(cfg.seed)
    torch.manual_seed(cfg.seed)
    torch.set_num_threads(1)  # one process per run; sweeps run processes in parallel
    e = cfg.env
    envs: dict[tuple[str, str], LLfTCEnv] = {}
    slots = []
    for scene, task in zip(cfg.scenes, cfg.tasks, strict=True):
        if (scene, task) not in envs:
            envs[(scene, task)] = LLfTCEnv(
                scene, task, navigation=e.navigation, grasp=e.grasp, max_actions=e.max_actions, seed=cfg.seed,
                move_step=e.move_step, rotate_degrees=e.rotate_degrees, look_degrees=e.look_degrees,
                visibility_distance=e.visibility_distance, interaction_distance=e.interaction_distance,
                render=cfg.video)
        slots.append(TaskSlot(Path(scene).stem, task, envs[(scene, task)]))
    dim = feature_dim(cfg.policy.features)
    net = PolicyNet(dim, hidden=cfg.policy.hidden)
    p = cfg.policy
    common = dict(lr=p.lr, steps=p.steps, batch_size=p.batch_size, seed=cfg.seed, optimizer=p.optimizer)
    extra = {"gem": dict(memory_strength=cfg.gem.memory_strength, eps=cfg.gem.eps),
             "ewc": dict(ewc_lambda=cfg.ewc.lambda_), "ewc_online": dict(ewc_lambda=cfg.ewc.lambda_, gamma=cfg.ewc.gamma),
             "agem": dict(sample_size=cfg.agem.sample_size)}.get(cfg.method, {})
    method = make_method(cfg.method, net, **common, **extra)
    buffer = SharedBuffer(cfg.buffer.capacity, dim, headroom=e.max_actions)
    pi_cls = INITIAL_POLICIES[p.initial]
    meta = {"schema": 1, "run": run_dir.name, "method": cfg.method, "protocol": cfg.protocol, "seed": cfg.seed,
            "task_order": [s.scene for s in slots], "tasks": list(cfg.tasks), "config": recorded_config(cfg),
            "config_hash": config_hash(cfg), "git_commit": git_commit(), "versions": versions()}
    trainer = Trainer(slots=slots, method=method, buffer=buffer, make_pi=pi_cls, feature_set=p.features,
                      protocol=cfg.protocol, epochs=cfg.epochs, max_actions=e.max_actions, seed=cfg.seed,
                      test_episodes=cfg.eval.test_episodes, test_seed_offset=cfg.eval.seed_offset,
                      every_cycle=cfg.eval.every_cycle, run_dir=run_dir, checkpoint_every=cfg.checkpoint_every,
                      meta=meta, on_episode=on_episode, video_dir=run_dir / "videos" if cfg.video else None)
    return trainer, list(envs.values())


def tables(results: dict) -> str:
    """The paper's Table 2 (test) and Table 3 (training) for a run, as text."""
    order = results["task_order"]
    pol = results["policies"]
    main = "llftc" if "llftc" in pol else next(iter(pol))
    final = pol[main]["final"]
    pi_final = pol.get("pi", pol[main])["final"]
    lines = [f"Table 2 (test, after all training; {main} vs pi alone)",
             f"{'#':>2} {'scene':16s} {'completed':>9s} {'actions ' + main:>14s} {'actions pi':>11s}"]
    for j, scene in enumerate(order):
        s = final["success"][j]
        lines.append(f"{j + 1:>2} {scene:16s} {('T' if s and s >= 0.5 else 'F') + f' ({s:.2f})':>9s} "
                     f"{final['actions'][j]:>14.1f} {pi_final['actions'][j]:>11.1f}")
    done = sum(1 for s in final["success"] if s and s >= 0.5)
    fmt = lambda v: "n/a" if v is None else f"{v:.2f}"  # noqa: E731
    lines.append(f"completed {done} of {len(order)} after all training")
    for p in results.get("metrics_by_policy", {}):
        mp = results["metrics_by_policy"][p]
        lines.append(f"{p} over the first pass (rows 0..T): ACC {fmt(mp.get('acc'))}, BWT {fmt(mp.get('bwt'))}, "
                     f"FWT {fmt(mp.get('fwt'))}, forgetting {fmt(mp.get('forgetting'))}, "
                     f"action ratio vs pi {fmt(mp.get('action_ratio_vs_pi'))}")
    train = [e for e in results["episodes"] if e["phase"] == "train"]
    if train:
        lines += ["", "Table 3 (training, mean per episode)",
                  f"{'#':>2} {'scene':16s} {'completions':>11s} {'fails':>7s} {'actions':>8s}"]
        for j, scene in enumerate(order):
            eps = [e for e in train if e["task"] == j]
            if eps:
                lines.append(f"{j + 1:>2} {scene:16s} {sum(e['success'] for e in eps) / len(eps):>11.2f} "
                             f"{sum(e['failed_actions'] for e in eps) / len(eps):>7.1f} "
                             f"{sum(e['actions'] for e in eps) / len(eps):>8.1f}")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- the run folder


def _resume_arg(argv: list[str]) -> str | None:
    """The value of ``--resume`` in ``argv`` (None when absent); parse_cli checks it again."""
    for i, a in enumerate(argv):
        if a == "--resume" and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith("--resume="):
            return a.split("=", 1)[1]
    return None


def read_results(run_dir: Path) -> dict:
    """``run_dir/results.json``; UsageError when it is missing or not a result file."""
    path = run_dir / "results.json"
    try:
        results = json.loads(path.read_text())
    except FileNotFoundError:
        raise UsageError(f"{run_dir} holds no results.json: not a run folder (a run folder is <output>/<run>, "
                         "e.g. runs/gem-cyclic-s0-<hash>, as printed by the run)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise UsageError(f"{path} is not valid JSON ({e}); restore it or start a new run") from None
    if not isinstance(results, dict) or not isinstance(results.get("config"), dict):
        raise UsageError(f"{path} has no 'config' mapping: not a result file of llftc_bench.run")
    return results


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def check_resume(stored: dict, base: Config, cfg: Config, run_dir: Path) -> None:
    """Refuse (UsageError) a resume whose flags change the config hash or the seed."""
    want, got = stored.get("config_hash"), config_hash(cfg)
    if got == want and cfg.seed == stored.get("seed"):
        return
    a, b = _flat(base.to_dict()), _flat(recorded_config(cfg))
    changed = [f"{k} {a.get(k)!r} -> {b.get(k)!r}" for k in b if a.get(k) != b.get(k)]
    what = "; ".join(changed) if changed else (
        f"none of its values, but this version of llftc_bench hashes them to {got} "
        f"(the run was made at commit {stored.get('git_commit')})")
    raise UsageError(f"--resume {run_dir}: that folder holds a run of config {want} (seed {stored.get('seed')}); "
                     f"these flags make config {got} (seed {cfg.seed}), changing {what}. A resume folder from "
                     f"another config cannot continue: run `python -m llftc_bench.run --resume {run_dir}` with "
                     "no other flags (it reads the config from results.json), or drop --resume for a new run")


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


# ----------------------------------------------------------------------------- logging


def _unique(names: list[str]) -> list[str]:
    return [f"{n} ({i + 1})" if names.count(n) > 1 else n for i, n in enumerate(names)]


def matrix_rows(trainer) -> tuple[list[str], list[str]]:
    """(row keys, row labels) of the matrices: "before training", "after <scene>" per task
    of the first pass, then the later test points ("epoch <e> after <scene>", "after all training")."""
    scenes = _unique([s.scene for s in trainer.slots])
    keys = [str(r) for r in range(len(scenes) + 1)]
    labels = ["before training", *[f"after {s}" for s in scenes]]
    for row in trainer.rows():
        if row.isdigit():
            continue
        keys.append(row)
        if row == "final":
            labels.append("after all training")
        else:  # c<e>.<k>
            e, k = row[1:].split(".")
            labels.append(f"epoch {int(e) + 1} after {scenes[int(k) - 1]}")
    return keys, labels


def log_results(logger, trainer, results: dict) -> None:
    """Every tested policy's success and action matrices as tables, and the summary."""
    keys, labels = matrix_rows(trainer)
    cols = _unique(list(results["task_order"]))
    T = len(cols)
    for policy, m in results["policies"].items():
        for what in ("success", "actions"):
            rows = [m[what][int(k)] if k.isdigit() else m[k][what] for k in keys]
            rows = [r if r is not None else [None] * T for r in rows]
            logger.log_matrix(f"matrices/{policy}_{what}", rows, labels, cols)
    summary = {"status": results["status"], "steps": results["progress"]["steps_done"],
               "wall_time_s": results["wall_time_s"], "peak_rss_mb": results["peak_rss_mb"],
               **results["metrics"]}
    for policy, metrics in results["metrics_by_policy"].items():
        summary.update({f"{policy}/{k}": v for k, v in metrics.items()})
    summary.update({f"method_stats/{k}": v for k, v in results["method_stats"].items()})
    logger.log_summary(summary)


# ----------------------------------------------------------------------------- main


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


def _main(argv: list[str]) -> int:
    stored = base = None
    resume = _resume_arg(argv)
    if resume is not None and Path(resume).is_dir():  # not a folder: parse_cli reports it with the rest
        stored = read_results(Path(resume))
        try:
            base = Config.from_dict(stored["config"], source=str(Path(resume) / "results.json"))
        except ConfigError as e:
            raise UsageError(f"cannot resume {resume}: {e}") from None
    try:
        cfg = parse_cli(argv, base=base)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    if cfg.resume:
        run_dir = Path(cfg.resume)
        check_resume(stored, base, cfg, run_dir)
    else:
        run_dir = Path(cfg.output) / run_name(cfg)
        results_path = run_dir / "results.json"
        if (results_path.exists() or (run_dir / "checkpoint.pt").exists()) and not cfg.overwrite:
            try:
                status = json.loads(results_path.read_text()).get("status")
            except (OSError, ValueError, AttributeError):
                status = "stopped"
            raise UsageError(f"{run_dir} already holds a {status} run; pass --overwrite to replace it"
                             + (f", or --resume {run_dir} to continue it" if status != "finished" else ""))
        if cfg.overwrite:
            clear_run(run_dir)
    run_dir = run_dir.resolve()
    results_path = run_dir / "results.json"

    from tqdm import tqdm

    from llftc_bench.methods import NonFiniteLossError
    from llftc_bench.outputs.loggers import RunLogger
    from llftc_bench.protocol.trainer import RunInterrupted

    # no bar when stderr is not a terminal (sweeps write it to log files)
    bar = tqdm(total=1, unit="episode", dynamic_ncols=True, file=sys.stderr, disable=None)
    logger = None

    def on_episode(rec: dict, done: int, total: int) -> None:
        logger.log_episode(rec, step=done - 1)
        bar.total = total
        bar.n = done
        bar.set_postfix_str(f"{rec['phase']} {rec['scene']} {rec['policy']} "
                            f"{'ok' if rec['success'] else 'fail'} {rec['actions']}a", refresh=False)
        bar.refresh()

    trainer, envs = build(cfg, run_dir, on_episode)
    handlers = {}
    try:
        if cfg.resume:
            try:
                trainer.resume()
            except (FileNotFoundError, ValueError, KeyError) as e:
                raise UsageError(f"cannot resume {run_dir}: {e}") from None
            if trainer.cursor >= len(trainer.schedule):
                bar.close()
                print(f"{run_dir} is a finished run; nothing to resume (pass --overwrite without --resume "
                      "to run it again)", file=sys.stderr)
                print(tables(trainer.results()))
                return 0
            trim_scalars(run_dir, trainer.cursor)
        logger = RunLogger(run_dir.parent, run_dir.name, {**trainer.meta["config"], "config_hash": trainer.meta[
            "config_hash"], "git_commit": trainer.meta["git_commit"]}, wandb_mode=cfg.wandb)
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
            results = trainer.run()
        except RunInterrupted as e:
            bar.close()
            print(f"\n{e}; checkpoint written to {trainer.checkpoint_path}. Resume with:\n  {resume_cmd}",
                  file=sys.stderr)
            return 128 + int(getattr(signal, trainer.stop_requested or "SIGINT", signal.SIGINT))
        except KeyboardInterrupt:
            bar.close()
            print(f"\nstopped at once; the last checkpoint ({trainer.saved_cursor} of {len(trainer.schedule)} "
                  f"steps) is kept. Resume with:\n  {resume_cmd}", file=sys.stderr)
            return 128 + signal.SIGINT
        except NonFiniteLossError as e:
            bar.close()
            step = trainer.schedule[trainer.cursor]
            where = (f"step {trainer.cursor + 1} of {len(trainer.schedule)} ({step['kind']} episode, task "
                     f"{step['task']} = {trainer.slots[step['task']].scene}, epoch {step.get('epoch')})")
            kept = (f"the last good checkpoint, {trainer.checkpoint_path}, holds the {trainer.saved_cursor} steps "
                    "before it" if trainer.saved_cursor else "no checkpoint had been written yet")
            print(f"error: non-finite training loss, method {cfg.method!r}, {where}: {e}. Nothing of this step "
                  f"was saved; {kept}. Fix: lower --policy.lr (now {cfg.policy.lr}) or the method's penalty "
                  "weight, then start a new run (resuming repeats the same step with the same numbers)",
                  file=sys.stderr)
            return EXIT_NONFINITE
        log_results(logger, trainer, results)
    finally:
        for sig, h in handlers.items():
            signal.signal(sig, h)
        for env in envs:
            env.close()
        if logger is not None:
            logger.close()
    bar.close()
    print(tables(results))
    times = trainer.checkpoint_times
    print(f"\nresults: {results_path}  ({results['wall_time_s']:.0f} s, peak {results['peak_rss_mb']:.0f} MB)")
    if times:
        print(f"checkpoints: {len(times)} written, {1000 * sum(times) / len(times):.1f} ms each on average "
              f"(max {1000 * max(times):.1f} ms; checkpoint.pt + results.json), checkpoint.pt "
              f"{trainer.checkpoint_bytes / 1024:.0f} KiB, results.json {results_path.stat().st_size / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
