"""The leaderboard's figures, from its CSV: the ranking (``leaderboard.png``) and pi_theta ACC
against the shared buffer's capacity (``budget.png``); :mod:`llftc_bench.cli.plot` writes them."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from llftc_bench.reports.figure_style import DPI, FONT_SIZE, plt, save


def read_leaderboard(csv_path: Path) -> list[dict]:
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


def _planned(r: dict) -> int:
    """The runs of a CSV row's grid (launched + missing, llftc_bench/analysis/run_counts.py); 0 without the counts."""
    return int(r.get("runs_launched") or 0) + int(r.get("runs_missing") or 0)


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
    rows = read_leaderboard(Path(csv_path))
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
                key=lambda r: (_planned(r) > int(r.get("seeds") or 0),  # a row with runs lost: unranked, last
                               -_rank(r) if math.isfinite(_rank(r)) else math.inf, r["method"]),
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
                    if _planned(r) > int(r.get("seeds") or 0):
                        n = f"{n} of {_planned(r)}"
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
    rows, sorted by capacity; and the rows with an unbounded or per-task buffer (the references)."""
    series: dict[tuple[str, str], list[tuple[int, float, float, float]]] = {}
    refs = []
    for r in rows:
        if not r.get("memory_capacity") or r["method"] in ("pi_only", "random"):
            continue
        key = "theta_acc" if math.isfinite(_f(r.get("theta_acc_mean", ""))) else "acc"
        point = (_f(r[f"{key}_mean"]), _f(r[f"{key}_low"]), _f(r[f"{key}_high"]))
        if r["memory_capacity"] == "unbounded":
            refs.append((f"{r['method']} (unbounded)", *point))
        elif r.get("memory_per_task") == "True":
            refs.append((f"{r['method']} ({r['memory_capacity']}/task)", *point))
        else:
            series.setdefault((r["method"], r["memory_selection"]), []).append((int(r["memory_capacity"]), *point))
    return {k: sorted(v) for k, v in sorted(series.items())}, refs


def plot_budget(csv_path: Path | str, path: Path | str) -> Path | None:
    """pi_theta ACC against the shared buffer's capacity, one line per (method, selection rule) with
    its 90% interval as error bars; rows with a per-task buffer (joint's unbounded reference) as
    horizontal lines with their interval as a band. Written only when the leaderboard holds at least
    two shared capacities (a budget axis); returns None otherwise."""
    series, refs = _budget_series(read_leaderboard(Path(csv_path)))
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
        save(fig, ax, path)
    return Path(path)


__all__ = ["plot_budget", "plot_leaderboard", "read_leaderboard"]
