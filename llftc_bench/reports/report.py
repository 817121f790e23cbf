"""What a run prints and logs at the end: the paper's Tables 2 and 3, the matrices as tables, the summary."""
from __future__ import annotations

from llftc_bench.analysis.table2 import completed as _completed
from llftc_bench.analysis.table2 import is_completed as _is_completed
from llftc_bench.protocol.results import RunResults, json_safe
from llftc_bench.protocol.schedule import Step, TaskProtocol, TestRow, tested_rows


def _unique(names: list[str]) -> list[str]:
    return [f"{n} ({i + 1})" if names.count(n) > 1 else n for i, n in enumerate(names)]


def tables(results: RunResults) -> str:
    """The paper's Table 2 (test) and Table 3 (training) for a run, as text."""
    order = results.meta.slot_names()
    pol = results.policies
    main = "llftc" if "llftc" in pol else next(iter(pol))
    final_s, final_a = pol[main].final
    pi_final_a = pol.get("pi", pol[main]).final[1]
    lines = [f"Table 2 (test, after all training; {main} vs pi alone)",
             f"{'#':>2} {'scene or task':16s} {'completed':>9s} {'actions ' + main:>14s} {'actions pi':>11s}"]
    for j, scene in enumerate(order):
        s = final_s[j]
        lines.append(f"{j + 1:>2} {scene:16s} {('T' if _is_completed(s) else 'F') + f' ({s:.2f})':>9s} "
                     f"{final_a[j]:>14.1f} {pi_final_a[j]:>11.1f}")
    done = _completed(final_s)
    fmt = lambda v: "n/a" if v is None or v != v else f"{v:.2f}"  # noqa: E731  (None or NaN: undefined)
    lines.append(f"completed {done} of {len(order)} after all training")
    for p, mp in results.metrics_by_policy.items():
        where = (f"pass {mp['pass']} of the cyclic protocol" if results.meta.protocol == TaskProtocol.CYCLIC and "pass" in mp
                 else "rows 0..T" if "pass" in mp else mp.get("rows", "the last row"))
        keys = ("acc", "bwt", "plasticity", "fwt", "forgetting", "action_ratio_vs_pi") if "bwt" in mp else \
            ("acc", "action_ratio_vs_pi")
        lines.append(f"{p} ({where}): " + ", ".join(f"{k.replace('_', ' ')} {fmt(mp.get(k))}" for k in keys))
        if mp.get("task_just_trained") and mp.get("task_final"):  # where a BWT comes from, task by task
            lines.append(f"{p} per task, just trained R[j, j] -> final R[T, j]: " + ", ".join(
                f"{name} {fmt(a)} -> {fmt(b)}" for name, a, b in zip(order, mp["task_just_trained"], mp["task_final"],
                                                                    strict=False)))
    c = results.combined
    if c:
        lines.append(f"LLfTC combined test - pi alone, same {c['episodes']} test seeds per task (row {c['row']}): "
                     f"success {c['success']['difference']:+.2f} [{c['success']['low']:+.2f}, "
                     f"{c['success']['high']:+.2f}], actions {c['actions']['difference']:+.1f} "
                     f"[{c['actions']['low']:+.1f}, {c['actions']['high']:+.1f}] (90% over episodes)")
    lines += support(results)
    train = [e for e in results.episodes if e.phase == "train"]
    if train:
        lines += ["", "Table 3 (training, mean per episode)",
                  f"{'#':>2} {'scene':16s} {'completions':>11s} {'fails':>7s} {'actions':>8s}"]
        for j, scene in enumerate(order):
            eps = [e for e in train if e.task == j]
            if eps:
                lines.append(f"{j + 1:>2} {scene:16s} {sum(e.success for e in eps) / len(eps):>11.2f} "
                             f"{sum(e.failed_actions for e in eps) / len(eps):>7.1f} "
                             f"{sum(e.actions for e in eps) / len(eps):>8.1f}")
    return "\n".join(lines)


def support(results: RunResults) -> list[str]:
    """What the run's size can and cannot support: the seeds, the episodes per cell and
    their Wilson half-width, and which metrics have no data."""
    from llftc_bench.evaluation.statistics import wilson_interval

    n = results.test_episodes or 1
    half = max((h - lo) / 2 for lo, h in (wilson_interval(k, n) for k in range(n + 1)))
    lines = ["", f"What this run supports: 1 seed, {n} test episode(s) per cell (row, task, policy), "
                 f"each from its own start pose on the reachable lattice."]
    lines.append(f"- per cell: a 95% Wilson interval of half-width up to {half:.2f} (the widest over 0..{n} successes); "
                 f"results.json policies.<p>.samples has every cell's n, successes and interval")
    lines.append("- NOT: an interval over seeds (one seed); differences between methods need several seeds "
                 "(python -m llftc_bench.compare, then the leaderboard's paired differences)")
    if results.libero.get("undefined"):
        lines.append(f"- NOT: LIBERO FWT/NBT/AUC ({results.libero['undefined']})")
    elif results.libero:
        lib = results.libero
        lines.append(f"- LIBERO (checkpoints: {lib.get('checkpoints')}): FWT {lib['fwt']:.2f}, NBT {lib['nbt']:.2f}, "
                     f"AUC {lib['auc']:.2f}")
    return lines


def matrix_rows(n_tasks: int, schedule: list[Step]) -> list[TestRow]:
    """The rows of the logged matrices: rows 0..T of the first pass, then the later rows
    the schedule tests (``c<e>.<k>``, ``final``) in test order."""
    later = [r for r in tested_rows(schedule) if not r.first_pass]
    return [*(TestRow(after=k) for k in range(n_tasks + 1)), *later]


def log_results(logger, results: RunResults, rows: list[TestRow]) -> None:
    """Every tested policy's success and action matrices as tables, and the summary."""
    cols = _unique(results.meta.slot_names())
    labels = [r.label(cols) for r in rows]
    T = len(cols)
    for policy, m in results.policies.items():
        for i, what in enumerate(("success", "actions")):
            cells = [m.row(r)[i] for r in rows]
            cells = [c if c is not None else [None] * T for c in cells]
            logger.log_matrix(f"matrices/{policy}_{what}", cells, labels, cols)
    summary = {"status": results.status, "steps": results.steps_done, "wall_time_s": results.wall_time_s,
               "peak_rss_mb": results.peak_rss_mb, **results.metrics}
    for policy, metrics in results.metrics_by_policy.items():
        summary.update({f"{policy}/{k}": v for k, v in metrics.items()})
    summary.update({f"method_stats/{k}": v for k, v in results.method_stats.items()})
    logger.log_summary(json_safe(summary))


def wandb_identity(cfg, config_hash: str) -> dict:
    """The wandb project, entity, group (the config hash: replicates and task orders of one
    config together) and tags (method, protocol, ``o<task order id>``) of a run."""
    from llftc_bench.config import order_id

    return dict(project=cfg.wandb_project, entity=cfg.wandb_entity, group=config_hash,
                tags=(cfg.method, cfg.protocol, f"o{order_id(cfg)}"))


def log_media(logger, run_dir) -> None:
    """After a run, to wandb (nothing when it is off): the run's plots (``plots/*.png``, drawn
    by :mod:`llftc_bench.cli.plot` when matplotlib is installed) and its test videos
    (``videos/*``, written with ``--video``)."""
    from pathlib import Path

    if not logger.wandb_active:
        return
    run_dir = Path(run_dir)
    images = {}
    try:
        from llftc_bench.reports.plot import load_results, plot_actions_over_training, plot_success_matrix
    except ImportError:  # matplotlib is an extra
        pass
    else:
        res = load_results(run_dir)
        (run_dir / "plots").mkdir(parents=True, exist_ok=True)
        for name, draw in (("success_matrix", plot_success_matrix), ("actions_over_training", plot_actions_over_training)):
            images[f"plots/{name}"] = draw(res, run_dir / "plots" / f"{name}.png")
    videos = {f"videos/{p.stem}": p for p in sorted((run_dir / "videos").glob("*")) if p.suffix in (".mp4", ".gif")}
    logger.log_media(images, videos)
