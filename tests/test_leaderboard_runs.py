"""The leaderboard's run counts (finished / launched / diverged / missing), its per-task diagonal and
late-learning column, and its refusal of a triple whose mean is outside its interval, on hand-built
result files and on every committed board."""
from __future__ import annotations

import csv
from pathlib import Path

import pytest
from test_leaderboard import _all_columns, _readme_table, put, with_episodes

from llftc_bench.analysis.episode_stats import late_tasks, per_task
from llftc_bench.analysis.run_counts import RunCounts
from llftc_bench.analysis.triples import check_triples, outside_triples
from llftc_bench.cli.leaderboard import main
from llftc_bench.protocol.results import read_results
from llftc_bench.reports.leaderboard import aggregate, collect, collect_all
from llftc_bench.reports.report import tables

REPO = Path(__file__).resolve().parents[1]
GOOD = [[0, 0], [1, 1], [1, 1]]  # ACC 1
POOR = [[0, 0], [1, 0], [0, 1]]  # ACC 0.5


def test_counts_label():
    assert RunCounts(10, 10).label() == "10" and RunCounts(10, 10).complete
    c = RunCounts(launched=9, finished=7, diverged=1, missing=1)
    assert (c.unfinished, c.planned, c.complete) == (1, 10, False)
    assert c.label() == "7 of 10 (1 diverged, 1 unfinished, 1 missing)"


def test_a_diverged_and_a_missing_run_are_counted_and_the_row_is_not_ranked(tmp_path):
    for s in range(4):
        put(tmp_path, with_episodes("finetune", s, POOR))
    for s in (0, 1):
        put(tmp_path, with_episodes("gem", s, GOOD))
    diverged = with_episodes("gem", 2, GOOD)
    diverged["status"] = "diverged"  # its 1.0 ACC would raise gem's mean if it were averaged
    put(tmp_path, diverged)  # gem's seed 3 has no file: missing, since finetune has it
    every = collect_all([tmp_path])
    rows = aggregate([r for r in every if r.finished], every)
    assert [r.method for r in rows] == ["finetune", "gem"]  # gem (ACC 1) after the complete finetune (0.5)
    gem, ft = rows[1], rows[0]
    assert gem.run_counts == RunCounts(launched=3, finished=2, diverged=1, missing=1)
    assert len(gem.seeds) == 2 and gem.theta["acc"].seeds == 2 and ft.run_counts.label() == "4"
    out = tmp_path / "out"
    assert main(["--runs", str(tmp_path), "--out", str(out)]) == 0
    table = {r["method"]: r for r in _all_columns(out)}
    assert table["gem"]["runs"] == "2 of 4 (1 diverged, 1 missing)" and table["finetune"]["runs"] == "4"
    main_rows = _readme_table((out / "README.md").read_text())
    assert [r["method"] for r in main_rows] == ["finetune", "gem"]
    assert main_rows[1]["runs"] == "2 of 4 (1 diverged, 1 missing)"
    csv_rows = {r["method"]: r for r in csv.DictReader((out / "results.csv").open())}
    assert [csv_rows["gem"][k] for k in ("seeds", "runs_launched", "runs_diverged", "runs_missing")] == \
        ["2", "3", "1", "1"]
    assert "- gem / sequential / gemxxxxxxxxx: 2 of 4 (1 diverged, 1 missing)" in (out / "README.md").read_text()


def test_a_group_with_no_finished_run_is_named_not_tabled(tmp_path):
    put(tmp_path, with_episodes("finetune", 0, POOR))
    lost = with_episodes("gem", 0, GOOD)
    lost["status"] = "diverged"
    put(tmp_path, lost)
    out = tmp_path / "out"
    assert main(["--runs", str(tmp_path), "--out", str(out)]) == 0
    readme = (out / "README.md").read_text()
    assert [r["method"] for r in _readme_table(readme)] == ["finetune"]
    assert "gem / sequential / gemxxxxxxxxx / cccccccccc: 0 of 1 (1 diverged); no finished run, so no row" in readme


def test_per_task_diagonal_and_final_and_the_tasks_learned_late(tmp_path):
    # gem, order kitchen, living: kitchen 0 right after its training, 1 at the end (+1: late); living 1, 1
    late = [[0, 0], [0, 1], [1, 1]]
    put(tmp_path, with_episodes("gem", 0, late))
    put(tmp_path, with_episodes("gem", 1, [[0, 0], [1, 1], [1, 1]]))  # kitchen 1 -> 1: the mean is 0.5 -> 1
    # the other order (living first): kitchen is trained last, its R[T, T] is its final; by position, it
    # does not dilute kitchen@1
    other = with_episodes("gem", 2, [[0, 0], [1, 1], [1, 1]])
    other["task_order"] = ["living", "kitchen"]
    put(tmp_path, other)
    row = aggregate(collect([tmp_path]))[0]
    assert row.tasks == {"kitchen@1": pytest.approx((0.5, 1.0)), "living@1": pytest.approx((1.0, 1.0)),
                         "kitchen@2": pytest.approx((1.0, 1.0)), "living@2": pytest.approx((1.0, 1.0))}
    assert list(row.tasks) == ["kitchen@1", "living@1", "kitchen@2", "living@2"]
    assert late_tasks(row.tasks) == ["kitchen@1"]  # +0.5: the tie counts
    assert late_tasks({"a": (0.2, 0.7), "b": (0.2, 0.69)}) == ["a"]
    assert per_task(None, []) == {}
    out = tmp_path / "out"
    assert main(["--runs", str(tmp_path), "--out", str(out)]) == 0
    table = _all_columns(out)[0]
    assert table["tasks learned late"] == "1 (kitchen@1)"
    assert table["per task: just trained R[j, j] -> final R[T, j]"] == \
        "kitchen@1 0.50 -> 1.00; living@1 1.00 -> 1.00; kitchen@2 1.00 -> 1.00; living@2 1.00 -> 1.00"
    r = next(csv.DictReader((out / "results.csv").open()))
    assert (r["late_tasks"], r["late_task_names"]) == ("1", "kitchen@1")


def test_the_run_summary_prints_each_task_just_trained_and_final():
    path = next((REPO / "leaderboards" / "budget" / "runs").glob("gem-*/results.json"))
    res = read_results(path)
    names = res.meta.slot_names()
    res.metrics_by_policy["pi_theta"].update(task_just_trained=[0.06] + [1.0] * (len(names) - 1),
                                             task_final=[0.9] + [1.0] * (len(names) - 1))
    line = next(ln for ln in tables(res).splitlines() if ln.startswith("pi_theta per task"))
    assert line.startswith(f"pi_theta per task, just trained R[j, j] -> final R[T, j]: {names[0]} 0.06 -> 0.90, ")


def test_a_triple_outside_its_interval_is_refused_naming_the_column():
    header = ["method", "protocol", "config_hash", "acc_mean", "acc_low", "acc_high", "x_mean", "x_low", "x_high"]
    assert outside_triples(header, ["gem", "cyclic", "h", "0.5", "0.4", "0.6", "", "", ""]) == []
    bad = ["single", "cyclic", "h", "0.5", "0.4", "0.6", "4.4", "3.6", "4.3"]
    assert outside_triples(header, bad) == ["x 4.4 [3.6, 4.3]"]
    with pytest.raises(ValueError, match=r"single/cyclic/h: x 4.4 \[3.6, 4.3\]: the mean is outside its interval"):
        check_triples(header, bad)


def test_every_committed_board_holds_each_mean_in_its_interval():
    files = sorted((REPO / "leaderboards").rglob("results.csv"))
    assert len(files) >= 7
    bad = []
    for f in files:
        with f.open(newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader)
            bad += [f"{f.relative_to(REPO)}: {b}" for row in reader for b in outside_triples(header, row)]
    assert bad == []
