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

import math
from pathlib import Path

import numpy as np

from llftc_bench.protocol.results import RunResults, read_results
from llftc_bench.reports.figure_style import DPI, FONT_SIZE, plt, save
from llftc_bench.reports.plot_boards import plot_budget, plot_leaderboard

__all__ = [
    "plot_success_matrix",
    "plot_actions_over_training",
    "plot_leaderboard",
    "plot_curve",
    "plot_budget",
    "load_results",
    "DEFAULT_LEADERBOARD",
]

DEFAULT_LEADERBOARD = Path("leaderboards/results.csv")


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
        save(fig, ax, path)
    return Path(path)
