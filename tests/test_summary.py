"""The README's methods x suites table (llftc_bench/cli/summary.py, llftc_bench/reports/summary.py)."""
from __future__ import annotations

import csv
from pathlib import Path

import pytest

from llftc_bench.cli import summary
from llftc_bench.reports import summary as summary_tables
from llftc_bench.reports.leaderboard import CSV_COLUMNS

REPO = Path(__file__).resolve().parents[1]


def board(root: Path, suite: str, rows: list[dict]) -> None:
    (root / suite).mkdir(parents=True)
    with (root / suite / "results.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, CSV_COLUMNS, restval="")
        w.writeheader()
        for r in rows:
            w.writerow(r)


def theta(method, acc, bwt, seeds=5, protocol="sequential"):
    return {"method": method, "protocol": protocol, "seeds": seeds, "episodes_per_cell": 10,
            "theta_acc_mean": acc[0], "theta_acc_low": acc[1], "theta_acc_high": acc[2],
            "theta_bwt_mean": bwt[0], "theta_bwt_low": bwt[1], "theta_bwt_high": bwt[2]}


def test_table_has_a_cell_per_method_and_suite_and_names_what_is_missing(tmp_path):
    board(tmp_path, "rooms", [theta("finetune", (0.4, 0.3, 0.5), (-0.2, -0.3, -0.1)),
                              theta("gem", (0.6, 0.5, 0.7), (0.0, -0.1, 0.1)),
                              theta("gem", (0.9, 0.9, 0.9), (0.0, 0.0, 0.0), seeds=1),  # fewer seeds: not shown
                              theta("er", (0.7, 0.6, 0.8), (0.0, 0.0, 0.0), seeds=2)])  # a sweep part-way
    board(tmp_path, "goals", [{"method": "pi_only", "protocol": "sequential", "seeds": 5, "episodes_per_cell": 0},
                              theta("gem", (0.5, 0.4, 0.6), ("", "", ""))])
    lines = summary_tables.table(tmp_path)
    assert lines[0] == "| method | rooms: ACC / BWT | goals: ACC / BWT |"
    assert lines[2] == "| gem | 0.60 [0.50, 0.70] / 0.00 [-0.10, 0.10] | 0.50 [0.40, 0.60] / n/a |"
    assert lines[3] == "| er | 0.70 [0.60, 0.80] / 0.00 [0.00, 0.00] | - |"
    assert lines[4] == "| finetune | 0.40 [0.30, 0.50] / -0.20 [-0.30, -0.10] | - |"
    assert "rooms: sequential, 2-5 runs per method" in lines[-2] and lines[-1] == "Not measured yet: paper, paper_learns, long, budget."
    assert "goals: sequential, 5 runs per method (seeds x task orders), 10 test episodes per cell" in lines[-2]


def test_a_budget_axis_shows_the_presets_buffer_and_a_methods_x_memory_table(tmp_path):
    def mem(method, acc, capacity, per_task, rule, seeds=10):
        return theta(method, (acc, acc - 0.1, acc + 0.1), (0.0, 0.0, 0.0), seeds) | {
            "memory_capacity": capacity, "memory_per_task": per_task, "memory_selection": rule}

    board(tmp_path, "budget", [mem("gem", 0.8, 300, False, "b"), mem("gem", 0.9, 1000, False, "b", seeds=4),
                               mem("er", 0.7, 300, False, "reservoir"), mem("er", 0.75, 300, False, "b"),
                               mem("joint", 0.99, 2000, True, "b"), mem("a_new_rule", 0.5, 300, False, "b")])
    lines = summary_tables.table(tmp_path)
    # the suites table: each method's row at budget's own buffer (300 b), though gem's 1000 row is better
    assert lines[2] == "| gem | 0.80 [0.70, 0.90] / 0.00 [0.00, 0.00] |"
    assert lines[3] == "| er | 0.75 [0.65, 0.85] / 0.00 [0.00, 0.00] |"
    assert lines[4] == "| joint | 0.99 [0.89, 1.09] / 0.00 [0.00, 0.00] |"
    i = lines.index("| method | 300 b | 300 reservoir | 1000 b | 2000/task b |")
    assert lines[i + 2:i + 6] == ["| gem | 0.80 [0.70, 0.90] (10) | - | 0.90 [0.80, 1.00] (4) | - |",
                                  "| er | 0.75 [0.65, 0.85] (10) | 0.70 [0.60, 0.80] (10) | - | - |",
                                  "| joint | - | - | - | 0.99 [0.89, 1.09] (10) |",
                                  "| a_new_rule | 0.50 [0.40, 0.60] (10) | - | - | - |"]  # not in ORDER: last
    assert "Suites with several buffers show the rows with their preset's: budget 300 b." in lines


def test_a_row_with_runs_lost_says_so_in_its_cell(tmp_path):
    lost = theta("gem", (0.6, 0.5, 0.7), (0.0, -0.1, 0.1), seeds=8) | {
        "runs_launched": 9, "runs_diverged": 1, "runs_missing": 1}
    whole = theta("er", (0.7, 0.6, 0.8), (0.0, 0.0, 0.0), seeds=10) | {
        "runs_launched": 10, "runs_diverged": 0, "runs_missing": 0}
    board(tmp_path, "rooms", [lost, whole])
    lines = summary_tables.table(tmp_path)
    assert lines[2] == "| gem | 0.60 [0.50, 0.70] / 0.00 [-0.10, 0.10] (8 of 10 runs) |"
    assert lines[3] == "| er | 0.70 [0.60, 0.80] / 0.00 [0.00, 0.00] |"


def test_write_replaces_only_the_block(tmp_path):
    board(tmp_path, "paper", [theta("gem", (0.2, 0.1, 0.3), (0.0, 0.0, 0.0), protocol="cyclic")])
    readme = tmp_path / "R.md"
    readme.write_text(f"intro\n{summary_tables.BEGIN}\nold\n{summary_tables.END}\noutro\n")
    assert summary.main(["--leaderboards", str(tmp_path), "--write", str(readme)]) == 0
    text = readme.read_text()
    assert text.startswith("intro\n") and text.endswith(f"{summary_tables.END}\noutro\n") and "old" not in text
    assert "| gem | 0.20 [0.10, 0.30] / 0.00 [0.00, 0.00] |" in text
    with pytest.raises(ValueError, match="no block between"):
        summary_tables.replace_block("no markers", ["x"])


def test_readme_table_is_the_commands_output():
    text = (REPO / "README.md").read_text()
    assert summary_tables.BEGIN in text, "README.md lost its suites table block"
    assert summary_tables.replace_block(text, summary_tables.table(REPO / "leaderboards")) == text, (
        "README.md's suites table is stale: run python -m llftc_bench.cli.summary --write README.md")
