"""``python -m llftc_bench.run --method gem``: one benchmark run.

Builds every object from the validated config (``llftc_bench/config.py``; presets in
``configs/``), runs the trainer's schedule with a progress bar, writes
``<output>/<run>/results.json`` (and a checkpoint after every episode), and prints the
paper's Tables 2 and 3 for the run. ``--resume runs/<run>`` continues a run that was
stopped (Ctrl-C or killed); a finished run is not overwritten without ``--overwrite``.
"""
from __future__ import annotations

import json
import platform
import signal
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from llftc_bench.config import Config, ConfigError, config_hash, parse_cli

REPO = Path(__file__).resolve().parents[1]


def git_commit() -> str:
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


def run_name(cfg: Config) -> str:
    return cfg.run_name or f"{cfg.method}-{cfg.protocol}-s{cfg.seed}-{config_hash(cfg)}"


def build(cfg: Config, run_dir: Path, on_episode=None):
    """Every object of a run, from its config (the only place a whole Config is read)."""
    import numpy as np
    import torch

    from llftc_bench.buffer import SharedBuffer
    from llftc_bench.envs.llftc_env import LLfTCEnv
    from llftc_bench.llftc.features import feature_dim
    from llftc_bench.llftc.initial_policy import INITIAL_POLICIES
    from llftc_bench.llftc.policy_net import PolicyNet
    from llftc_bench.methods import make_method
    from llftc_bench.trainer import TaskSlot, Trainer

    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    torch.set_num_threads(1)  # one process per run; sweeps run processes in parallel
    e = cfg.env
    envs: dict[tuple[str, str], LLfTCEnv] = {}
    slots = []
    for scene, task in zip(cfg.scenes, cfg.tasks, strict=True):
        if (scene, task) not in envs:
            envs[(scene, task)] = LLfTCEnv(
                scene, task, navigation=e.navigation, grasp=e.grasp, max_actions=e.max_actions, seed=cfg.seed,
                move_step=e.move_step, rotate_degrees=e.rotate_degrees, look_degrees=e.look_degrees,
                visibility_distance=e.visibility_distance, interaction_distance=e.interaction_distance)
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
            "task_order": [s.scene for s in slots], "tasks": list(cfg.tasks), "config": cfg.to_dict(),
            "config_hash": config_hash(cfg), "git_commit": git_commit(), "versions": versions()}
    trainer = Trainer(slots=slots, method=method, buffer=buffer, make_pi=pi_cls, feature_set=p.features,
                      protocol=cfg.protocol, epochs=cfg.epochs, max_actions=e.max_actions, seed=cfg.seed,
                      test_episodes=cfg.eval.test_episodes, test_seed_offset=cfg.eval.seed_offset,
                      every_cycle=cfg.eval.every_cycle, run_dir=run_dir, checkpoint_every=cfg.checkpoint_every,
                      meta=meta, on_episode=on_episode)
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
    m = results.get("metrics", {})
    done = sum(1 for s in final["success"] if s and s >= 0.5)
    lines.append(f"completed {done} of {len(order)}; ACC {m.get('acc')}, BWT {m.get('bwt')}, FWT {m.get('fwt')}, "
                 f"forgetting {m.get('forgetting')}, action ratio vs pi {m.get('action_ratio_vs_pi')}")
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


def main(argv: list[str] | None = None) -> int:
    try:
        cfg = parse_cli(argv)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    run_dir = Path(cfg.resume) if cfg.resume else Path(cfg.output) / run_name(cfg)
    results_path = run_dir / "results.json"
    if not cfg.resume and results_path.exists() and not cfg.overwrite:
        status = json.loads(results_path.read_text()).get("status")
        print(f"error: {run_dir} already holds a {status} run; pass --overwrite to replace it"
              + (f", or --resume {run_dir} to continue it" if status != "finished" else ""), file=sys.stderr)
        return 2
    from tqdm import tqdm

    bar = tqdm(total=1, unit="episode", dynamic_ncols=True, file=sys.stderr)

    def on_episode(rec: dict, done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.set_postfix_str(f"{rec['phase']} {rec['scene']} {rec['policy']} "
                            f"{'ok' if rec['success'] else 'fail'} {rec['actions']}a", refresh=False)
        bar.refresh()

    trainer, envs = build(cfg, run_dir, on_episode)
    if cfg.resume:
        try:
            trainer.resume()
        except (FileNotFoundError, ValueError) as e:
            print(f"error: cannot resume {run_dir}: {e}", file=sys.stderr)
            return 2
    elif cfg.overwrite and run_dir.exists():
        for f in ("checkpoint.pt", "results.json"):
            (run_dir / f).unlink(missing_ok=True)
    bar.n = trainer.cursor

    def stop(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    try:
        results = trainer.run()
    except KeyboardInterrupt:
        trainer.save()
        bar.close()
        print(f"\nstopped; checkpoint written. Resume with: python -m llftc_bench.run --resume {run_dir}",
              file=sys.stderr)
        return 130
    finally:
        for env in envs:
            env.close()
    bar.close()
    print(tables(results))
    print(f"\nresults: {results_path}  ({results['wall_time_s']:.0f} s, peak {results['peak_rss_mb']:.0f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
