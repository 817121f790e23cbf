"""Figures: the PNGs exist, are real images of a sensible size, and the numbers drawn into
them are the numbers of the result file."""

from __future__ import annotations

import json

import matplotlib.image
import matplotlib.pyplot as plt
import numpy as np
import pytest

from llftc_bench.cli import plot
from llftc_bench.cli.leaderboard import main as leaderboard_main
from llftc_bench.reports import plot as figures
from llftc_bench.reports import plot_boards

ORDER = ["kitchen", "kitchen_island", "dining", "living", "studio"]


def synthetic_result(seed=0, method="gem", protocol="cyclic", acc_shift=0.0, epochs=3, per_task=4):
    rng = np.random.default_rng(seed)
    T = len(ORDER)
    R = np.clip(np.tril(np.full((T + 1, T), 0.7), -1) + 0.1 + acc_shift, 0, 1).round(2).tolist()
    A = (200 - 150 * np.array(R)).round(1).tolist()
    episodes = []
    for epoch in range(epochs):
        for t, scene in enumerate(ORDER):
            for _ in range(per_task):
                actions = int(max(3, 200 - 40 * epoch - 10 * t + rng.integers(-15, 15)))
                episodes.append(
                    {
                        "task": t,
                        "scene": scene,
                        "epoch": epoch,
                        "phase": "train",
                        "policy": "pi",
                        "after_task": None,
                        "seed": int(rng.integers(1000)),
                        "success": actions < 200,
                        "actions": actions,
                        "failed_actions": 2,
                        "chosen_by": {"pi": actions},
                        "wall_time": 0.3,
                        "reason": "",
                    }
                )
        episodes.append(
            {
                "task": 0,
                "scene": "kitchen",
                "epoch": epoch,
                "phase": "test",
                "policy": "llftc",
                "after_task": 1,
                "seed": 3,
                "success": True,
                "actions": 12,
            }
        )
    return {
        "schema": 1,
        "run": f"{method}-{protocol}-s{seed}-ab12cd34ef56",
        "method": method,
        "protocol": protocol,
        "seed": seed,
        "task_order": ORDER,
        "config": {},
        "config_hash": "ab12cd34ef56",
        "git_commit": "unknown",
        "versions": {},
        "status": "finished",
        "episodes": episodes,
        "matrices": {"success": R, "actions": A},
        "policies": {},
        "metrics": {
            "acc": float(np.mean(R[-1])),
            "bwt": -0.1,
            "fwt": 0.1,
            "forgetting": 0.1,
            "mean_actions": A[-1],
            "action_forgetting": 1.0,
            "action_ratio_vs_pi": 0.6,
        },
        "metrics_by_policy": {},
        "wall_time_s": 10.0,
        "peak_rss_mb": 500.0,
        "method_stats": {},
    }


def write_run(root, res):
    d = root / res["run"]
    d.mkdir(parents=True)
    (d / "results.json").write_text(json.dumps(res))
    return d


def _check_png(path, min_h=300, min_w=400):
    assert path.is_file()
    assert path.stat().st_size > 10_000, path.stat().st_size
    img = matplotlib.image.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    assert img.shape[0] >= min_h and img.shape[1] >= min_w, img.shape
    # not blank: many distinct colours
    assert len(np.unique(img.reshape(-1, img.shape[2])[::7], axis=0)) > 50
    return img


@pytest.fixture
def runs(tmp_path):
    root = tmp_path / "lb_runs"
    dirs = [
        write_run(root, synthetic_result(seed=0)),
        write_run(root, synthetic_result(seed=1, acc_shift=0.1)),
        write_run(root, synthetic_result(seed=0, method="finetune", acc_shift=-0.1)),
        write_run(root, synthetic_result(seed=0, method="gem", protocol="sequential", acc_shift=0.05)),
        write_run(root, synthetic_result(seed=0, method="ewc", protocol="sequential", acc_shift=-0.05)),
    ]
    return root, dirs


def test_cli_writes_three_pngs(runs, tmp_path, capsys):
    root, dirs = runs
    lb = tmp_path / "lb"
    assert leaderboard_main(["--runs", str(root), "--out", str(lb)]) == 0
    capsys.readouterr()
    out = tmp_path / "figs"
    assert plot.main([str(dirs[0]), "--leaderboard", str(lb / "results.csv"), "--out", str(out)]) == 0
    for name in ("success_matrix.png", "actions_over_training.png", "leaderboard.png"):
        _check_png(out / name)
    assert capsys.readouterr().out.count("wrote ") == 3


def test_default_out_and_missing_default_leaderboard_is_skipped(runs, monkeypatch, tmp_path, capsys):
    _, dirs = runs
    monkeypatch.chdir(tmp_path)  # no leaderboards/results.csv here
    assert plot.main([str(dirs[0])]) == 0
    assert sorted(p.name for p in (dirs[0] / "plots").iterdir()) == ["actions_over_training.png", "success_matrix.png"]
    assert "leaderboard.png skipped" in capsys.readouterr().out
    assert plot.main([str(dirs[0]), "--leaderboard", "nope.csv"]) == 2
    assert "nope.csv" in capsys.readouterr().err


def test_missing_run_is_named(tmp_path, capsys):
    assert plot.main([str(tmp_path / "no_such_run")]) == 2
    assert "no_such_run" in capsys.readouterr().err


def test_success_matrix_cells_hold_the_matrix_numbers(runs, tmp_path, monkeypatch):
    _, dirs = runs
    res = figures.load_results(dirs[0])
    captured = {}
    real_close = plt.close

    def keep(fig=None):  # read the figure's texts before it is closed
        if fig is not None and hasattr(fig, "axes") and fig.axes:
            ax = fig.axes[0]
            captured["cells"] = [t.get_text() for t in ax.texts]
            captured["yticks"] = [t.get_text() for t in ax.get_yticklabels()]
            captured["xticks"] = [t.get_text() for t in ax.get_xticklabels()]
            captured["title"] = ax.get_title()
        real_close(fig)

    monkeypatch.setattr(plt, "close", keep)
    _check_png(figures.plot_success_matrix(res, tmp_path / "R.png"))
    R = res.matrices["success"]
    assert captured["cells"] == [f"{v:.2f}" for row in R for v in row]
    assert captured["yticks"] == ["before training"] + [f"after {t}" for t in ORDER]
    assert captured["xticks"] == ORDER
    assert "gem / cyclic / seed 0" in captured["title"]


def test_actions_lines_one_per_task_with_the_episode_actions(runs, tmp_path, monkeypatch):
    _, dirs = runs
    res = figures.load_results(dirs[0])
    captured = {}
    real_close = plt.close

    def keep(fig=None):
        if fig is not None and hasattr(fig, "axes") and fig.axes:
            ax = fig.axes[0]
            captured["lines"] = {
                ln.get_label(): (list(ln.get_xdata()), list(ln.get_ydata()))
                for ln in ax.get_lines()
                if not ln.get_label().startswith("_")
            }
            captured["labels"] = (ax.get_xlabel(), ax.get_ylabel())
        real_close(fig)

    monkeypatch.setattr(plt, "close", keep)
    _check_png(figures.plot_actions_over_training(res, tmp_path / "a.png"))
    train = [e for e in res.episodes if e.phase == "train"]
    assert len(captured["lines"]) == 5
    for t, scene in enumerate(ORDER):
        xs, ys = captured["lines"][f"task {t}: {scene}"]
        # NaN breaks the line where other tasks' episodes come in between (one per later epoch)
        assert sum(map(np.isnan, xs)) == 2 and np.array_equal(np.isnan(xs), np.isnan(ys))
        assert [x for x in xs if not np.isnan(x)] == [i for i, e in enumerate(train) if e.task == t]
        assert [y for y in ys if not np.isnan(y)] == [float(e.actions) for e in train if e.task == t]
    assert all(captured["labels"])


def test_curve_lines_are_the_curve_of_the_result_file(runs, tmp_path, monkeypatch):
    _, dirs = runs
    res = figures.load_results(dirs[0])
    res.curve = [{"row": "0", "success": [0.0, 0.1, 0.0, 0.0, 0.2]},
                 {"row": "5", "success": [0.5, 0.6, 0.7, 0.8, 0.9]},
                 {"row": "final", "success": [1.0, 0.9, 0.8, 0.7, 0.6]}]
    captured = {}
    real_close = plt.close

    def keep(fig=None):
        if fig is not None and hasattr(fig, "axes") and fig.axes:
            ax = fig.axes[0]
            captured["lines"] = {ln.get_label(): list(ln.get_ydata()) for ln in ax.get_lines()}
            captured["xticks"] = [t.get_text() for t in ax.get_xticklabels()]
        real_close(fig)

    monkeypatch.setattr(plt, "close", keep)
    _check_png(figures.plot_curve(res, tmp_path / "c.png"))
    names = figures._task_names(res, 5)
    for j in range(5):
        assert captured["lines"][names[j]] == [p["success"][j] for p in res.curve]
    assert captured["lines"]["mean"] == pytest.approx([0.06, 0.7, 0.8])
    assert captured["xticks"] == ["0", "5", "final"]
    res.curve = []
    assert figures.plot_curve(res, tmp_path / "none.png") is None and not (tmp_path / "none.png").exists()


def test_slot_names_are_scenes_tasks_or_both():
    """Tables and plots name a slot by what tells it apart: the paper's rooms by scene, the
    goals suite's one kitchen by task, a repeat of both by scene:task."""
    from llftc_bench.protocol.results import RunMeta

    def meta(scenes, tasks):
        return RunMeta(run="r", method="gem", protocol="sequential", seed=0, task_order=scenes, tasks=tasks,
                       config={}, config_hash="h")
    assert meta(["kitchen", "living"], ["pickup_apple"] * 2).slot_names() == ["kitchen", "living"]
    assert meta(["kf", "kf"], ["pickup_mug", "light_on"]).slot_names() == ["pickup_mug", "light_on"]
    assert meta(["kf", "kf", "x"], ["a", "a", "a"]).slot_names() == ["kf:a", "kf:a", "x:a"]
    assert meta(["kf", "kf"], []).slot_names() == ["kf", "kf"]  # schema 1: no tasks


def test_budget_plot_has_a_line_per_method_and_rule_at_its_capacities(tmp_path):
    import csv

    cols = ["method", "protocol", "config_hash", "acc_mean", "acc_low", "acc_high", "theta_acc_mean",
            "theta_acc_low", "theta_acc_high", "memory_capacity", "memory_per_task", "memory_selection"]
    table = [("gem", 300, "False", "b", 0.8), ("gem", 1000, "False", "b", 0.9), ("er", 300, "False", "reservoir", 0.7),
             ("er", 1000, "False", "reservoir", 0.75), ("joint", 2000, "True", "b", 0.97), ("random", 300, "False", "b", 0.1)]
    path = tmp_path / "results.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for m, cap, per_task, rule, acc in table:
            w.writerow([m, "sequential", "h", acc, acc - 0.1, acc + 0.05, acc, acc - 0.1, acc + 0.05, cap, per_task, rule])
    series, refs = plot_boards._budget_series(plot_boards.read_leaderboard(path))
    assert list(series) == [("er", "reservoir"), ("gem", "b")]
    assert series[("er", "reservoir")] == [pytest.approx((300, 0.7, 0.6, 0.75)), pytest.approx((1000, 0.75, 0.65, 0.8))]
    assert series[("gem", "b")] == [pytest.approx((300, 0.8, 0.7, 0.85)), pytest.approx((1000, 0.9, 0.8, 0.95))]
    assert len(refs) == 1 and refs[0][0] == "joint (2000/task)"       # random is a baseline: no line
    assert refs[0][1:] == pytest.approx((0.97, 0.87, 1.02))
    _check_png(figures.plot_budget(path, tmp_path / "budget.png"))
    one = tmp_path / "one.csv"
    one.write_text("\n".join(path.read_text().splitlines()[:2]) + "\n")  # a single capacity: no axis, no figure
    assert figures.plot_budget(one, tmp_path / "none.png") is None and not (tmp_path / "none.png").exists()
