"""Figures of one run and of the leaderboard (matplotlib, Agg backend: no display needed).

``python -m llftc_bench.plot runs/<run> [--leaderboard leaderboards/results.csv] [--out DIR]``
writes into ``DIR`` (default: ``runs/<run>/plots``):

Result files are read through :func:`llftc_bench.protocol.results.read_results` (schema 1
and 2).

- ``success_matrix.png``: the success matrix R of ``results.json`` (``matrices.success``,
  the method's main test policy) as a heatmap with the rate in each cell; rows "before
  training", "after <task 1>", ...; columns the tasks in training order.
- ``actions_over_training.png``: actions of every training episode (``phase == "train"``)
  against the training-episode index (in the order of ``episodes``), one line per task,
  with dotted lines where an epoch starts (when there are at most 20 epoch spans, i.e. the
  cyclic protocol; in the sequential protocol the task colours show the structure).
- ``curve.png``: the continual-evaluation curve (``results.json`` ``curve``): every task's
  success at each evaluation point (row 0, then after each task or each pass), one line
  per task, and their mean; written when the file has a curve.
- ``leaderboard.png``: the ranking: pi_theta's ACC per leaderboard row with its 90%
  two-level interval (``theta_acc_*``; rows without per-episode records: the file
  metric's seed-level interval, ``acc_*``) as error bars, bars grouped by protocol;
  written when the leaderboard CSV exists (a missing default CSV is skipped with a
  message, a missing ``--leaderboard`` given explicitly is an error).
- ``budget.png``: pi_theta ACC against the shared buffer's capacity per method and selection
  rule, with the per-task (unbounded) rows as reference lines; written when the leaderboard
  CSV has at least two shared capacities (the ``budget`` suite).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections.abc import Sequence
from pathlib import Path

try:
    import matplotlib
except ImportError as e:  # an optional extra: say which
    raise ImportError(f"llftc-plot (llftc_bench.plot) needs matplotlib ({e}); install it with "
                      "pip install 'llftc_bench[plot]'") from e

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after choosing the backend
import numpy as np  # noqa: E402

from llftc_bench.config.validate import not_a_folder  # noqa: E402
from llftc_bench.protocol.results import RunResults, read_results  # noqa: E402

__all__ = [
    "plot_success_matrix",
    "plot_actions_over_training",
    "plot_leaderboard",
    "plot_curve",
    "plot_budget",
    "load_results",
    "main",
    "DEFAULT_LEADERBOARD",
]

DEFAULT_LEADERBOARD = Path("leaderboards/results.csv")
FONT_SIZE = 10
DPI = 150


def load_results(run: Path | str) -> RunResults:
    """``results.json`` of a run folder (or the file itself), read by
    :func:`llftc_bench.protocol.results.read_results`; errors name the path."""
    try:
        return read_results(run)
    except FileNotFoundError as err:
        raise FileNotFoundError(f"{err}. Fix: pass the folder of a run the trainer wrote.") from None


def _title(res: RunResults) -> str:
    return f"{res.meta.method} / {res.meta.protocol} / seed {res.meta.seed}"


def _task_names(res: RunResults, T: int) -> list[str]:
    order = res.meta.slot_names()
    if len(order) == T:
        return [str(t) for t in order]
    return [f"task {j}" for j in range(T)]


def plot_success_matrix(res: RunResults, path: Path | str) -> Path:
    """Heatmap of ``res.matrices["success"]`` (T+1 rows, T columns) with numbers in cells."""
    R = res.matrices.get("success")
    if not R:
        raise ValueError(
            f"run {res.meta.run!r}: results.json has no matrices.success; expected the (T+1) x T success "
            f"matrix. Fix: plot a finished run (status {res.status!r})."
        )
    M = np.array([[np.nan if v is None else float(v) for v in row] for row in R], dtype=float)
    n_rows, T = M.shape
    names = _task_names(res, T)
    row_labels = ["before training"] + [f"after {names[i] if i < T else f'task {i}'}" for i in range(n_rows - 1)]
    with plt.rc_context({"font.size": FONT_SIZE}):
        fig, ax = plt.subplots(figsize=(1.3 * T + 3.2, 0.6 * n_rows + 1.8))
        im = ax.imshow(np.ma.masked_invalid(M), vmin=0.0, vmax=1.0, cmap="viridis", aspect="auto")
        for i in range(n_rows):
            for j in range(T):
                v = M[i, j]
                text = "n/a" if not math.isfinite(v) else f"{v:.2f}"
                color = "black" if math.isfinite(v) and v > 0.6 else "white"
                if not math.isfinite(v):
                    color = "black"
                ax.text(j, i, text, ha="center", va="center", color=color, fontsize=FONT_SIZE)
        ax.set_xticks(range(T), names, rotation=30, ha="right")
        ax.set_yticks(range(n_rows), row_labels)
        ax.set_xlabel("evaluated task")
        ax.set_ylabel("training stage")
        ax.set_title(f"Success rate R (main test policy): {_title(res)}")
        cbar = fig.colorbar(im, ax=ax)
        cbar.set_label("success rate")
        fig.tight_layout()
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
    return Path(path)


def plot_actions_over_training(res: RunResults, path: Path | str) -> Path:
    """Actions per training episode, one line per task, against the training-episode index."""
    train = [e for e in res.episodes if e.phase == "train" and e.actions is not None]
    if not train:
        raise ValueError(
            f"run {res.meta.run!r}: results.json has no training episodes (phase 'train') with actions. "
            f"Fix: plot a run that trained (not a test-only or pi-only run without training episodes)."
        )
    order = res.meta.slot_names()
    with plt.rc_context({"font.size": FONT_SIZE}):
        fig, ax = plt.subplots(figsize=(10.5, 4.8))
        by_task: dict[int, list[tuple[int, float]]] = {}
        names: dict[int, str] = {}
        for idx, e in enumerate(train):
            t = e.task
            by_task.setdefault(t, []).append((idx, float(e.actions)))
            names.setdefault(t, str(order[t] if 0 <= t < len(order) else e.scene or f"task {t}"))
        marker = "o" if len(train) <= 200 else None
        for t in sorted(by_task):
            # A line only joins consecutive episodes of the task: in the cyclic protocol other
            # tasks come in between, and a segment across them would suggest data that is not there.
            xs: list[float] = []
            ys: list[float] = []
            for k, (x, y) in enumerate(by_task[t]):
                if k and x != by_task[t][k - 1][0] + 1:
                    xs.append(math.nan)
                    ys.append(math.nan)
                xs.append(x)
                ys.append(y)
            ax.plot(xs, ys, marker=marker, markersize=3, linewidth=1.2, label=f"task {t}: {names[t]}")
        # epochs: dotted lines where the epoch number changes, names centred on each span (top axis)
        epochs = [e.epoch for e in train]
        starts = [0] + [i for i in range(1, len(train)) if epochs[i] != epochs[i - 1]]
        # Only when there are few spans (the cyclic protocol): in the sequential protocol the epoch
        # changes every few episodes and the task colours already show the structure.
        if 1 < len(starts) <= 20 and all(epochs[s] is not None for s in starts):
            for i in starts[1:]:
                ax.axvline(i - 0.5, color="grey", linestyle=":", linewidth=0.8)
            ends = starts[1:] + [len(train)]
            top = ax.secondary_xaxis("top")
            top.set_xticks(
                [(s + e - 1) / 2 for s, e in zip(starts, ends, strict=True)], [f"epoch {epochs[s]}" for s in starts]
            )
            top.tick_params(length=0, labelsize=FONT_SIZE - 1)
        ax.set_xlabel("training episode (index over the whole run)")
        ax.set_ylabel("actions in the episode")
        ax.set_ylim(bottom=0)
        ax.set_title(f"Actions per training episode: {_title(res)}")
        ax.legend(title="task", loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=FONT_SIZE - 1)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
    return Path(path)


def plot_curve(res: RunResults, path: Path | str) -> Path | None:
    """The continual-evaluation curve of ``res`` (None when it has none)."""
    points = res.curve
    if not points:
        return None
    T = len(points[0]["success"])
    names = _task_names(res, T)
    x = np.arange(len(points))
    with plt.rc_context({"font.size": FONT_SIZE}):
        fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * len(points) + 3.0), 4.2))
        for j in range(T):
            ax.plot(x, [p["success"][j] for p in points], marker="o", linewidth=1.2, label=names[j])
        ax.plot(x, [float(np.mean(p["success"])) for p in points], color="black", linewidth=2.2, label="mean")
        ax.set_xticks(x, [str(p["row"]) for p in points], rotation=30 if len(points) > 8 else 0)
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("evaluation point (row of the test schedule)")
        ax.set_ylabel(f"success rate ({res.main or 'main'} policy)")
        ax.set_title(f"Continual evaluation: {_title(res)}", pad=8)
        _save(fig, ax, path)
    return Path(path)


def _save(fig, ax, path: Path | str) -> None:
    """A figure's grid and outside legend, then write it as a PNG and close it."""
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=FONT_SIZE - 1)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _read_leaderboard(csv_path: Path) -> list[dict]:
    with Path(csv_path).open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    missing = [
        c for c in ("method", "protocol", "config_hash", "acc_mean", "acc_low", "acc_high") if rows and c not in rows[0]
    ]
    if not rows or missing:
        raise ValueError(
            f"{csv_path}: expected the leaderboard CSV of `python -m llftc_bench.leaderboard` with at least one row "
            f"and the columns method, protocol, config_hash, acc_mean, acc_low, acc_high"
            + (f" (missing {missing})" if missing else " (it has no rows)")
            + ". Fix: regenerate it with python -m llftc_bench.leaderboard."
        )
    return rows


def _f(s: str) -> float:
    return float(s) if s not in ("", None) else math.nan


def _rank(r: dict) -> float:
    """The number a leaderboard row is ranked by: pi_theta's ACC, else the file metric's."""
    t = _f(r.get("theta_acc_mean", ""))
    return t if math.isfinite(t) else _f(r["acc_mean"])


def plot_leaderboard(csv_path: Path | str, path: Path | str) -> Path:
    """Bars of ACC per leaderboard row with the 90% interval as error bars, one group per
    protocol, one colour per method. A method with several rows in a protocol (configs or
    commits) gets one bar per row, labelled with its config hash."""
    rows = _read_leaderboard(Path(csv_path))
    protocols = sorted({r["protocol"] for r in rows})
    methods = sorted({r["method"] for r in rows})
    colors = {m: plt.get_cmap("tab10")(i % 10) for i, m in enumerate(methods)}
    with plt.rc_context({"font.size": FONT_SIZE}):
        n_bars = len(rows)
        fig, ax = plt.subplots(figsize=(max(6.0, 0.75 * n_bars + 1.5 * len(protocols) + 2.0), 4.8))
        x = 0.0
        group_centres, tick_pos, tick_lab = [], [], []
        seen_methods: set[str] = set()
        for p in protocols:
            members = sorted(
                (r for r in rows if r["protocol"] == p),
                key=lambda r: (-_rank(r) if math.isfinite(_rank(r)) else math.inf, r["method"]),
            )
            multi = {m for m in methods if sum(r["method"] == m for r in members) > 1}
            start = x
            for r in members:
                key = "theta_acc" if math.isfinite(_f(r.get("theta_acc_mean", ""))) else "acc"
                mean, low, high = _f(r[f"{key}_mean"]), _f(r[f"{key}_low"]), _f(r[f"{key}_high"])
                m = r["method"]
                label = None if m in seen_methods else m
                seen_methods.add(m)
                if math.isfinite(mean):
                    ax.bar(x, mean, width=0.8, color=colors[m], label=label, edgecolor="black", linewidth=0.5)
                    if math.isfinite(low) and math.isfinite(high):
                        ax.errorbar(
                            x, mean, yerr=[[mean - low], [high - mean]], color="black", capsize=4, linewidth=1.2
                        )
                    n = r.get("seeds", "?")
                    ax.text(
                        x,
                        (high if math.isfinite(high) else mean) + 0.02,
                        f"{mean:.2f}\nn={n}",
                        ha="center",
                        va="bottom",
                        fontsize=FONT_SIZE - 1,
                    )
                else:
                    ax.text(x, 0.02, "n/a", ha="center", va="bottom", fontsize=FONT_SIZE - 1)
                tick_pos.append(x)
                tick_lab.append(f"{m}\n{r['config_hash'][:6]}" if m in multi else m)
                x += 1.0
            group_centres.append(((start + x - 1.0) / 2.0, p))
            x += 0.8  # gap between protocols
        ax.set_xticks(tick_pos, tick_lab, rotation=30 if n_bars > 8 else 0, ha="right" if n_bars > 8 else "center")
        ax.set_ylim(0.0, 1.18)
        ax.set_ylabel("pi_theta ACC (final mean success rate)")
        ax.set_xlabel("method, grouped by protocol")
        for centre, p in group_centres:
            ax.text(centre, 1.13, p, ha="center", va="center", fontsize=FONT_SIZE + 1, fontweight="bold")
        ax.set_title("Ranking: pi_theta ACC, mean over seeds with 90% two-level interval", pad=8)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(title="method", loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=FONT_SIZE - 1)
        fig.tight_layout()
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
    return Path(path)


def _budget_series(rows: list[dict]) -> tuple[dict[tuple[str, str], list[tuple[int, float, float, float]]],
                                                  list[tuple[str, float, float, float]]]:
    """From leaderboard rows: per (method, selection) the (capacity, ACC, low, high) of its shared-buffer
    rows, sorted by capacity; and the rows with a per-task buffer (the unbounded references)."""
    series: dict[tuple[str, str], list[tuple[int, float, float, float]]] = {}
    refs = []
    for r in rows:
        if not r.get("memory_capacity") or r["method"] in ("pi_only", "random"):
            continue
        key = "theta_acc" if math.isfinite(_f(r.get("theta_acc_mean", ""))) else "acc"
        point = (_f(r[f"{key}_mean"]), _f(r[f"{key}_low"]), _f(r[f"{key}_high"]))
        if r.get("memory_per_task") == "True":
            refs.append((f"{r['method']} ({r['memory_capacity']}/task)", *point))
        else:
            series.setdefault((r["method"], r["memory_selection"]), []).append((int(r["memory_capacity"]), *point))
    return {k: sorted(v) for k, v in sorted(series.items())}, refs


def plot_budget(csv_path: Path | str, path: Path | str) -> Path | None:
    """pi_theta ACC against the shared buffer's capacity, one line per (method, selection rule) with
    its 90% interval as error bars; rows with a per-task buffer (joint's unbounded reference) as
    horizontal lines with their interval as a band. Written only when the leaderboard holds at least
    two shared capacities (a budget axis); returns None otherwise."""
    series, refs = _budget_series(_read_leaderboard(Path(csv_path)))
    if len({c for pts in series.values() for c, *_ in pts}) < 2:
        return None
    with plt.rc_context({"font.size": FONT_SIZE}):
        fig, ax = plt.subplots(figsize=(7.5, 4.8))
        cmap = plt.get_cmap("tab10")
        for i, ((method, rule), pts) in enumerate(series.items()):
            x = np.array([c for c, *_ in pts], dtype=float)
            m, lo, hi = (np.array(v) for v in zip(*[p[1:] for p in pts], strict=True))
            ax.errorbar(x * (1 + 0.02 * (i - len(series) / 2)), m, yerr=[m - lo, hi - m], marker="o", capsize=4,
                        color=cmap(i % 10), linestyle="-" if rule == "b" else "--", label=f"{method}, {rule}")
        for j, (label, m, lo, hi) in enumerate(refs):
            color = cmap((len(series) + j) % 10)
            ax.axhline(m, color=color, linestyle=":", label=label)
            if math.isfinite(lo) and math.isfinite(hi):
                ax.axhspan(lo, hi, color=color, alpha=0.12)
        ax.set_xscale("log")
        caps = sorted({c for pts in series.values() for c, *_ in pts})
        ax.set_xticks(caps, [str(c) for c in caps])
        ax.set_ylim(0.0, 1.05)
        ax.set_xlabel("shared buffer capacity (entries over all tasks)")
        ax.set_ylabel("pi_theta ACC")
        ax.set_title("pi_theta ACC against the memory budget, 90% two-level interval", pad=8)
        _save(fig, ax, path)
    return Path(path)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m llftc_bench.plot", description="PNG figures of a run and the leaderboard."
    )
    p.add_argument("run", type=Path, help="run folder holding results.json, e.g. runs/gem-cyclic-s0-ab12cd34ef56")
    p.add_argument(
        "--leaderboard",
        type=Path,
        default=None,
        help=f"leaderboard CSV for leaderboard.png (default: {DEFAULT_LEADERBOARD}, skipped when absent)",
    )
    p.add_argument("--out", type=Path, default=None, help="output folder (default: <run>/plots)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; prints each written file; errors go to stderr with status 2."""
    args = _parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        res = load_results(args.run)
        out = args.out or (args.run if args.run.is_dir() else args.run.parent) / "plots"
        blocker = not_a_folder(out)
        if blocker is not None:
            raise NotADirectoryError(f"--out {out}: {blocker} is a file, not a folder; expected a folder for the "
                                     "PNGs (created when missing). Fix: pass another --out")
        lb = args.leaderboard or DEFAULT_LEADERBOARD
        if lb.is_file():
            _read_leaderboard(lb)  # a malformed leaderboard is refused before anything is written
        elif args.leaderboard is not None:
            raise FileNotFoundError(
                f"--leaderboard {lb} does not exist; expected the CSV written by python -m llftc_bench.leaderboard. "
                f"Fix: generate it first, or leave --leaderboard out."
            )
        out.mkdir(parents=True, exist_ok=True)
        written = [
            plot_success_matrix(res, out / "success_matrix.png"),
            plot_actions_over_training(res, out / "actions_over_training.png"),
        ]
        c = plot_curve(res, out / "curve.png")
        if c is not None:
            written.append(c)
        if lb.is_file():
            written.append(plot_leaderboard(lb, out / "leaderboard.png"))
            b = plot_budget(lb, out / "budget.png")
            if b is not None:
                written.append(b)
        else:
            print(f"no leaderboard CSV at {lb}: leaderboard.png skipped")
    except (FileNotFoundError, NotADirectoryError, ValueError, UnicodeDecodeError) as err:
        print(f"llftc_bench.plot: error: {err}", file=sys.stderr)
        return 2
    except (TypeError, KeyError, IndexError, AttributeError) as err:  # a result file of odd values
        print(f"llftc_bench.plot: error: {args.run}: holds values of the wrong type ({type(err).__name__}: {err}); "
              "expected a result file of llftc_bench.run. Fix: re-run it", file=sys.stderr)
        return 2
    for w in written:
        print(f"wrote {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
