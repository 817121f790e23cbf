"""Leaderboard from synthetic result files: numbers against means and intervals worked out
by hand (two seeds: the 90% bootstrap interval of the mean is [min, max]; one seed: the
value itself) and against scipy's percentile bootstrap; groups never mixed; unfinished
runs skipped; reproducible bytes."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from llftc_bench.cli.leaderboard import main
from llftc_bench.protocol.results import RunResults
from llftc_bench.reports import leaderboard
from llftc_bench.reports.leaderboard import aggregate, collect, collect_all, write

ORDER = ["kitchen", "kitchen_island", "dining", "living", "studio"]


def make_result(
    method="gem",
    protocol="cyclic",
    seed=0,
    config_hash="aaaaaaaaaaaa",
    git_commit="c" * 40,
    status="finished",
    acc=0.6,
    bwt=-0.1,
    fwt=0.2,
    forgetting=0.1,
    mean_actions=(10.0, 20.0, 30.0, 40.0, 50.0),
    ratio=0.5,
    wall=100.0,
    rss=600.0,
    task_order=ORDER,
    config=None,
):
    T = len(task_order)
    R = [[0.0] * T for _ in range(T + 1)]
    return {
        "schema": 1,
        "run": f"{method}-{protocol}-s{seed}-{config_hash}",
        "method": method,
        "protocol": protocol,
        "seed": seed,
        "task_order": list(task_order),
        "config": config or {"lr": 0.001, "buffer": {"capacity": 300}},
        "config_hash": config_hash,
        "git_commit": git_commit,
        "versions": {"llftc_bench": "0.1.0", "torch": "2.13.0", "python": "3.11.7"},
        "status": status,
        "episodes": [],
        "matrices": {"success": R, "actions": R},
        "policies": {},
        "metrics": {
            "acc": acc,
            "bwt": bwt,
            "fwt": fwt,
            "forgetting": forgetting,
            "mean_actions": list(mean_actions),
            "action_forgetting": 0.0,
            "action_ratio_vs_pi": ratio,
        },
        "metrics_by_policy": {},
        "wall_time_s": wall,
        "peak_rss_mb": rss,
        "method_stats": {},
        "an_extra_key_from_a_later_schema": {"ignored": True},
    }


def put(root: Path, res: dict) -> Path:
    d = root / res["run"]
    d.mkdir(parents=True)
    (d / "results.json").write_text(json.dumps(res))
    return d / "results.json"


@pytest.fixture
def three_runs(tmp_path):
    """2 seeds of config A (gem), 1 seed of config B (gem, other hash), 1 unfinished run of A."""
    runs = tmp_path / "runs"
    put(
        runs,
        make_result(
            seed=0,
            acc=0.6,
            bwt=-0.2,
            fwt=0.1,
            forgetting=0.3,
            mean_actions=(10, 20, 30, 40, 50),
            ratio=0.4,
            wall=100.0,
            rss=600.0,
        ),
    )
    put(
        runs,
        make_result(
            seed=1,
            acc=0.8,
            bwt=0.0,
            fwt=0.3,
            forgetting=0.1,
            mean_actions=(20, 20, 20, 20, 20),
            ratio=0.6,
            wall=120.0,
            rss=640.0,
        ),
    )
    put(
        runs,
        make_result(
            config={"lr": 0.01, "buffer": {"capacity": 300}},  # config B: another grid of runs than A's
            seed=0,
            config_hash="bbbbbbbbbbbb",
            acc=0.3,
            bwt=-0.5,
            fwt=0.0,
            forgetting=0.5,
            mean_actions=(50, 50, 50, 50, 100),
            ratio=0.9,
            wall=90.0,
            rss=500.0,
        ),
    )
    # unfinished: a 1.0 ACC that would shift config A's mean if it were counted
    put(runs, make_result(seed=2, status="running", acc=1.0))
    return runs


def _parse_cell(cell: str) -> tuple[float, float, float]:
    m = re.fullmatch(r"(-?[\d.]+) \[(-?[\d.]+), (-?[\d.]+)\]", cell)
    assert m, cell
    return tuple(float(x) for x in m.groups())


def _readme_table(readme: str) -> list[dict[str, str]]:
    """The first Markdown table of ``readme`` (the main table of README.md, the full table of
    all-columns.md), one dict per row."""
    lines = readme.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("|"))
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    table = lines[start:end]
    header = [c.strip() for c in table[0].strip("|").split("|")]
    return [dict(zip(header, [c.strip() for c in ln.strip("|").split("|")], strict=True)) for ln in table[2:]]


def _all_columns(out: Path) -> list[dict[str, str]]:
    return _readme_table((out / "all-columns.md").read_text())


def test_numbers_equal_hand_computed_means_and_intervals(three_runs, tmp_path):
    out = tmp_path / "lb"
    assert main(["--runs", str(three_runs), "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 2  # A (2 seeds, the running one skipped) and B: never mixed
    a, b = sorted(rows, key=lambda r: r["config_hash"])
    assert (a["config_hash"], a["seeds"], a["task_orders"], a["method"], a["protocol"]) == (
        "aaaaaaaaaaaa",
        "2",
        "1",
        "gem",
        "cyclic",
    )
    assert (b["config_hash"], b["seeds"]) == ("bbbbbbbbbbbb", "1")

    # Config A, seeds 0 and 1. Mean = (x0 + x1) / 2. Bootstrap of the mean of 2 values: each
    # resample mean is x0, (x0+x1)/2 or x1 with probability 1/4, 1/2, 1/4, so with 4000
    # resamples the 5% and 95% quantiles are min and max.
    # mean actions per seed: (10+20+30+40+50)/5 = 30 and 20 -> mean 25, interval [20, 30].
    expect_a = {
        "acc": (0.7, 0.6, 0.8),
        "bwt": (-0.1, -0.2, 0.0),
        "fwt": (0.2, 0.1, 0.3),
        "forgetting": (0.2, 0.1, 0.3),
        "mean_actions": (25.0, 20.0, 30.0),
        "action_ratio_vs_pi": (0.5, 0.4, 0.6),
        "wall_time_s": (110.0, 100.0, 120.0),
        "peak_rss_mb": (620.0, 600.0, 640.0),
    }
    # Config B, one seed: the interval is the value itself. mean actions (4*50+100)/5 = 60.
    expect_b = {
        "acc": (0.3,) * 3,
        "bwt": (-0.5,) * 3,
        "fwt": (0.0,) * 3,
        "forgetting": (0.5,) * 3,
        "mean_actions": (60.0,) * 3,
        "action_ratio_vs_pi": (0.9,) * 3,
        "wall_time_s": (90.0,) * 3,
        "peak_rss_mb": (500.0,) * 3,
    }
    for row, expect in ((a, expect_a), (b, expect_b)):
        for key, (mean, low, high) in expect.items():
            got = tuple(float(row[f"{key}_{p}"]) for p in ("mean", "low", "high"))
            assert got == pytest.approx((mean, low, high), abs=1e-12), (row["config_hash"], key)

    # all-columns.md: same numbers, formatted, one row per group; A, with a run stopped part-way, says so
    # and is listed after the complete row B, unranked (llftc_bench/analysis/run_counts.py)
    readme = (out / "README.md").read_text()
    table = _all_columns(out)
    assert [r["config hash"] for r in table] == ["bbbbbbbbbbbb", "aaaaaaaaaaaa"]
    assert table[1]["runs"] == "2 of 3 (1 unfinished)" and table[1]["task orders (n distinct)"] == "1"
    assert (a["runs_launched"], a["runs_diverged"], a["runs_missing"]) == ("3", "0", "0")
    assert table[1]["ACC"] == "0.70 [0.60, 0.80]"
    assert table[1]["BWT"] == "-0.10 [-0.20, 0.00]"
    assert _parse_cell(table[1]["mean actions"]) == (25.0, 20.0, 30.0)
    assert _parse_cell(table[1]["peak memory (MB)"]) == (620.0, 600.0, 640.0)
    assert table[0]["ACC"] == "0.30 [0.30, 0.30]" and table[0]["runs"] == "1"
    assert _parse_cell(table[0]["action ratio vs pi"]) == (0.9, 0.9, 0.9)
    # the README's main table: the same rows and cells, two gem rows told apart by config and commit
    main_rows = _readme_table(readme)
    assert [r["method"] for r in main_rows] == ["gem (bbbbbbbbbbbb, cccccccccc)", "gem (aaaaaaaaaaaa, cccccccccc)"]
    assert _parse_cell(main_rows[1]["mean actions"]) == (25.0, 20.0, 30.0)
    assert main_rows[1]["runs"] == "2 of 3 (1 unfinished)"
    assert _parse_cell(main_rows[0]["wall time (s)"]) == (90.0, 90.0, 90.0)
    assert "## Runs lost" in readme and "- gem / cyclic / aaaaaaaaaaaa: 2 of 3 (1 unfinished)" in readme
    # how it was generated, and no date (regenerating is reproducible)
    for text in (readme, (out / "all-columns.md").read_text()):
        assert f"python -m llftc_bench.leaderboard --runs {three_runs} --out {out}" in text
        assert not re.search(r"\b20\d\d-\d\d-\d\d\b", text)
        assert "running" not in text and "s2-" not in text
    assert "-s0-aaaaaaaaaaaa/results.json`" in (out / "all-columns.md").read_text()


def test_readme_is_the_main_table_figure_gates_and_provenance(tmp_path):
    """README.md: title, command, ranking figure, a main table of MAIN_COLUMNS (at most 14),
    the gates, then the provenance from the result files; every column in all-columns.md."""
    runs = tmp_path / "runs"
    for s, wall in ((0, 100.0), (1, 130.5)):
        put(runs, with_episodes("gem", s, [[0, 0], [1, 1], [1, 1]]) | {"wall_time_s": wall})
        put(runs, with_episodes("finetune", s, [[0, 0], [1, 0], [0, 1]]) | {"wall_time_s": 50.0})
    out = tmp_path / "out"
    (out / "plots").mkdir(parents=True)
    (out / "plots" / "ranking.png").write_bytes(b"png")
    assert main(["--runs", str(runs), "--out", str(out), "--suite", "goals"]) == 0
    text = (out / "README.md").read_text()
    lines = text.splitlines()
    assert lines[0] == "# llftc_bench leaderboard: suite `goals`"
    assert lines[5] == f"python -m llftc_bench.leaderboard --runs {runs} --out {out} --suite goals"
    headings = [ln for ln in lines if ln.startswith("## ")]
    assert headings == ["## Main table", "## Rows identical to another row", "## Learnability gates", "## Provenance"]
    figure = text.index("![pi_theta ACC per row with its 90% interval](plots/ranking.png)")
    assert text.index("```") < figure < text.index("## Main table")
    header = [c.strip() for c in next(ln for ln in lines if ln.startswith("|")).strip("|").split("|")]
    assert header == list(leaderboard.MAIN_COLUMNS) and len(header) <= 14
    assert {"pi_theta ACC", "pi_theta BWT", "ACC - finetune", leaderboard.TIES_HEADER} <= set(header)
    main_rows = {r["method"]: r for r in _readme_table(text)}
    assert main_rows["gem"]["pi_theta ACC"] == "1.00 [1.00, 1.00]" and main_rows["gem"]["runs"] == "2"
    assert main_rows["gem"]["ACC - finetune"] == "0.50 [0.50, 0.50]"
    assert _parse_cell(main_rows["gem"]["wall time (s)"]) == (115.2, 100.0, 130.5)
    # every other column is in all-columns.md, with the same cells for the shared ones
    every = {r["method"]: r for r in _all_columns(out)}
    assert set(every["gem"]) > set(header) and "peak memory (MB)" not in header
    assert all(every["gem"][c] == main_rows["gem"][c] for c in header)
    assert "[all-columns.md](all-columns.md)" in text and "[results.csv](results.csv)" in text
    # provenance: the commit, runs, wall time summed and per run, from the result files
    prov = text[text.index("## Provenance"):]
    assert f"Commit `{'c' * 40}`: 4 runs, wall time 330.5 s (5.5 min) summed." in prov
    assert "| gem | 2 | 0, 1 | 1 | 230.5 | 115.2 | 100.0-130.5 |" in prov
    assert "| finetune | 2 | 0, 1 | 1 | 100.0 | 50.0 | 50.0-50.0 |" in prov
    assert "Package versions: llftc_bench 0.1.0, python 3.11.7, torch 2.13.0." in prov
    # no ranking figure: no image link
    main(["--runs", str(runs), "--out", str(tmp_path / "bare")])
    assert "![" not in (tmp_path / "bare" / "README.md").read_text()


def test_provenance_names_the_sweep_file_that_covers_the_runs(tmp_path):
    sweeps = tmp_path / "baselines"
    sweeps.mkdir()
    (sweeps / "a_small.yaml").write_text("suite: goals\nmethods: [gem]\nseeds: [0]\nprotocols: [cyclic]\n")
    (sweeps / "b_other_suite.yaml").write_text("suite: rooms\nmethods: [gem]\nseeds: [0, 1]\nprotocols: [cyclic]\n")
    (sweeps / "c_goals.yaml").write_text("suite: goals\nmethods: [gem, er]\nseeds: [0, 1]\nprotocols: [cyclic]\n")
    (sweeps / "d_broken.yaml").write_text("suite: [goals\n")
    results = [RunResults.from_json(make_result(seed=s)) for s in (0, 1)]
    lines = leaderboard.provenance_lines(results, "goals", sweeps)
    assert "Sweep: `python -m llftc_bench.compare " + (sweeps / "c_goals.yaml").as_posix() + "`" in "\n".join(lines)
    assert not any(ln.startswith("Sweep:") for ln in leaderboard.provenance_lines(results, "long", sweeps))


def test_regenerating_gives_the_same_bytes(three_runs, tmp_path):
    main(["--runs", str(three_runs), "--out", str(tmp_path / "one")])
    main(["--runs", str(three_runs), "--out", str(tmp_path / "one")])
    first = {p: (tmp_path / "one" / p).read_bytes() for p in ("results.csv", "README.md", "all-columns.md")}
    every = collect_all([three_runs])
    write(aggregate(collect([three_runs]), every), tmp_path / "two", command="x", every=every)
    assert (tmp_path / "two" / "results.csv").read_bytes() == first["results.csv"]
    main(["--runs", str(three_runs), "--out", str(tmp_path / "one")])
    assert {p: (tmp_path / "one" / p).read_bytes() for p in first} == first


def test_interval_matches_scipy_percentile_bootstrap(tmp_path):
    # Five seeds: no hand formula, so compare with scipy's independent percentile bootstrap
    # (another random stream, so within Monte Carlo error) and the mean exactly.
    accs = [0.2, 0.5, 0.55, 0.7, 0.9]
    runs = tmp_path / "runs"
    for s, v in enumerate(accs):
        put(runs, make_result(seed=s, acc=v))
    (row,) = aggregate(collect([runs]))
    st = row.stats["acc"]
    assert st.mean == pytest.approx(sum(accs) / 5)
    ref = scipy.stats.bootstrap(
        (np.array(accs),),
        np.mean,
        n_resamples=40000,
        confidence_level=0.9,
        method="percentile",
        rng=np.random.default_rng(1),
    ).confidence_interval
    assert st.low == pytest.approx(ref.low, abs=0.02)
    assert st.high == pytest.approx(ref.high, abs=0.02)
    assert st.low < st.mean < st.high


def test_commits_and_protocols_are_separate_rows_sorted_by_protocol_then_acc():
    results = [
        make_result(method="ewc", acc=0.5),
        make_result(method="gem", acc=0.9),
        make_result(method="gem", acc=0.1, git_commit="d" * 40),  # same config, other code: own row
        make_result(method="finetune", protocol="sequential", acc=0.99),
        make_result(method="gem", protocol="sequential", acc=0.4),
    ]
    typed = []
    for i, r in enumerate(results):
        typed.append(RunResults.from_json(r))
        typed[-1].path = Path(f"r{i}")
    rows = aggregate(typed)
    assert [(r.protocol, r.method, r.git_commit[0], r.acc) for r in rows] == [
        ("cyclic", "gem", "c", 0.9),
        ("cyclic", "ewc", "c", 0.5),
        ("cyclic", "gem", "d", 0.1),
        ("sequential", "finetune", "c", 0.99),
        ("sequential", "gem", "c", 0.4),
    ]


def test_undefined_metrics_and_version_warning(tmp_path):
    runs = tmp_path / "runs"
    put(runs, make_result(seed=0, bwt=None, ratio=None))
    r1 = make_result(seed=1, bwt=-0.3, ratio=None)
    r1["versions"]["torch"] = "2.14.0"
    put(runs, r1)
    out = tmp_path / "lb"
    main(["--runs", str(runs), "--out", str(out)])
    (row,) = _all_columns(out)
    assert row["BWT"] == "-0.30 [-0.30, -0.30] (1/2 seeds)"
    assert row["action ratio vs pi"] == "n/a"
    (crow,) = csv.DictReader((out / "results.csv").open())
    assert crow["action_ratio_vs_pi_mean"] == "" and float(crow["bwt_mean"]) == -0.3
    assert "package versions differ" in (out / "README.md").read_text()


def test_duplicate_seed_is_an_error_naming_both_files(tmp_path):
    put(tmp_path / "x", make_result(seed=0))
    put(tmp_path / "y", make_result(seed=0))
    with pytest.raises(ValueError, match=r"results.json and .*results.json .*seed=0"):
        aggregate(collect([tmp_path / "x", tmp_path / "y"]))


def test_folder_without_finished_results_is_named(tmp_path, capsys):
    runs = tmp_path / "only_running"
    put(runs, make_result(status="running"))
    with pytest.raises(FileNotFoundError, match="only_running.*no finished result"):
        collect([runs])
    assert main(["--runs", str(runs), "--out", str(tmp_path / "lb")]) == 2
    err = capsys.readouterr().err
    assert str(runs) in err and "1 not finished" in err
    assert not (tmp_path / "lb").exists()
    with pytest.raises(FileNotFoundError, match="does_not_exist"):
        collect([tmp_path / "does_not_exist"])


def test_default_runs_folder_is_the_committed_one(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    put(tmp_path / "leaderboards" / "runs", make_result(acc=0.25))
    put(tmp_path / "runs", make_result(method="not_committed", acc=1.0))  # never read by default
    assert main([]) == 0
    rows = list(csv.DictReader((tmp_path / "leaderboards" / "results.csv").open()))
    assert [(r["method"], float(r["acc_mean"])) for r in rows] == [("gem", 0.25)]
    assert leaderboard.DEFAULT_RUNS == Path("leaderboards/runs")


def test_wandb_offline_table(three_runs, tmp_path, monkeypatch):
    monkeypatch.setenv("WANDB_DIR", str(tmp_path / "wb"))
    monkeypatch.setenv("WANDB_SILENT", "true")
    monkeypatch.setenv("WANDB_BASE_URL", "http://127.0.0.1:9")
    monkeypatch.delenv("WANDB_API_KEY", raising=False)
    (tmp_path / "wb").mkdir()
    out = tmp_path / "lb"
    assert (
        main(["--runs", str(three_runs), "--out", str(out), "--wandb", "offline", "--log-dir", str(tmp_path / "logs")])
        == 0
    )
    assert len(list((tmp_path / "wb").glob("wandb/offline-run-*/files/media/table/leaderboard_*.table.json"))) == 1
    logged = list(csv.reader((tmp_path / "logs" / "leaderboard" / "leaderboard.csv").open()))
    assert logged[2][leaderboard.table_rows([])[0].index("ACC")] == "0.70 [0.60, 0.80]"  # A: after complete B


def test_pi_theta_columns_come_from_metrics_by_policy(tmp_path):
    a = make_result(seed=0)
    a["metrics_by_policy"] = {"pi_theta": {"acc": 0.2, "bwt": -0.5, "forgetting": 0.5}}
    b = make_result(seed=1)
    b["metrics_by_policy"] = {"pi_theta": {"acc": 0.4, "bwt": -0.25, "forgetting": 0.25}}
    c = make_result(method="pi_only", seed=0)  # no pi_theta: n/a
    for r in (a, b, c):
        put(tmp_path, r)
    rows = {r.method: r for r in aggregate(collect([tmp_path]))}
    # two seeds: mean of (0.2, 0.4) = 0.3, 90% bootstrap interval of two values = [min, max]
    assert rows["gem"].stats["theta_acc"].mean == pytest.approx(0.3)
    assert (rows["gem"].stats["theta_bwt"].low, rows["gem"].stats["theta_bwt"].high) == pytest.approx((-0.5, -0.25))
    assert rows["pi_only"].stats["theta_acc"].n_defined == 0


# ----------------------------------------------------------------------------- per-episode (schema 2)


def with_episodes(method, seed, R, llftc_last=1.0, pi_first=(True, False), E=2):
    """A sequential 2-task result whose pi_theta episodes give the cell means of ``R``
    (rows 0..2, all E episodes of a cell alike), llftc tested in the last row, pi in row 0."""
    res = make_result(method=method, protocol="sequential", seed=seed, config_hash=method[:12].ljust(12, "x"),
                      task_order=["kitchen", "living"])
    res["schema"] = 2
    res["config"] = {"method": method, "epochs": 1, "run_name": f"{method}-{seed}"}
    res["metrics_by_policy"] = {"pi_theta": {"acc": 0.0, "pass": 1}}
    eps = []
    for row in range(3):
        for j in range(2):
            for i in range(E):
                base = {"task": j, "scene": "s", "phase": "test", "after_task": str(row), "seed": 1000 + 10 * j + i,
                        "actions": 5}
                eps.append({**base, "policy": "pi_theta", "success": bool(R[row][j])})
                if row == 2:
                    eps.append({**base, "policy": "llftc", "success": bool(llftc_last)})
                if row == 0:
                    eps.append({**base, "policy": "pi", "success": pi_first[i]})
    res["episodes"] = eps
    return res


def test_pi_theta_columns_paired_differences_and_aggregates_from_episodes(tmp_path):
    gem_R = [[0, 0], [1, 1], [1, 1]]  # ACC 1, BWT 0, plasticity 1, forgetting 0, FWT 1
    ft_R = [[0, 0], [1, 0], [0, 1]]  # ACC 0.5, BWT -1, plasticity 1, forgetting 1, FWT 0
    for s in (0, 1):
        put(tmp_path, with_episodes("gem", s, gem_R))
        put(tmp_path, with_episodes("finetune", s, ft_R))
        put(tmp_path, with_episodes("ewc", s, ft_R))  # finetune's outcomes: not told apart
    rows = {r.method: r for r in aggregate(collect([tmp_path]))}
    g, f, e = rows["gem"], rows["finetune"], rows["ewc"]
    assert g.episodes == 2 and len(g.seeds) == 2
    got = {k: (g.theta[k].value, g.theta[k].low, g.theta[k].high) for k in g.theta}
    # every episode of a cell alike: resampling changes nothing, the intervals are the points
    assert got == {"acc": pytest.approx((1, 1, 1)), "bwt": pytest.approx((0, 0, 0)),
                   "plasticity": pytest.approx((1, 1, 1)), "forgetting": pytest.approx((0, 0, 0)),
                   "fwt": pytest.approx((1, 1, 1))}
    assert (f.theta["acc"].value, f.theta["bwt"].value, f.theta["forgetting"].value) == pytest.approx((0.5, -1, 1))
    acc, bwt = g.vs_finetune["acc"], g.vs_finetune["bwt"]
    assert (acc.value, acc.low, acc.high, bwt.value) == pytest.approx((0.5, 0.5, 0.5, 1.0))
    assert acc.distinguishable and acc.seeds == 2 and acc.episodes == 2
    assert not e.vs_finetune["acc"].distinguishable and e.vs_finetune["acc"].value == pytest.approx(0.0)
    assert f.vs_finetune == {"acc": None, "bwt": None}
    # every pair: ewc and finetune have the same outcomes, gem is 0.5 above both on every resample
    assert (g.ties, e.ties, f.ties) == ([], ["finetune"], ["ewc"])
    # LLfTC (all succeed in the last row) - pi (episode 0 succeeds, 1 fails) = 1 - 0.5
    assert g.combined.value == pytest.approx(0.5) and g.combined.low <= 0.5 <= g.combined.high
    # IQM of the per-seed ACC (1, 1); P(gem > finetune) on the final row: task 0 1 vs 0 -> 1, task 1 tie -> 0.5
    assert g.agg.iqm_acc == pytest.approx(1.0) and g.agg.p_improvement == pytest.approx(0.75)
    write(list(rows.values()), tmp_path / "out")
    table = {r["method"]: r for r in _all_columns(tmp_path / "out")}
    assert table["gem"]["ACC - finetune"] == "0.50 [0.50, 0.50]"
    assert table["ewc"]["ACC - finetune"] == "0.00 [0.00, 0.00] ≈"
    assert (table["ewc"]["ACC not told apart from (paired)"], table["gem"]["ACC not told apart from (paired)"]) == \
        ("finetune", "-")
    assert table["gem"]["test episodes per cell"] == "2" and table["gem"]["pi_theta ACC"] == "1.00 [1.00, 1.00]"


def test_suite_flag_writes_the_suites_gates_into_the_readme(tmp_path):
    for s in (0, 1):
        put(tmp_path, with_episodes("gem", s, [[0, 0], [1, 1], [1, 1]]))
        put(tmp_path, with_episodes("finetune", s, [[0, 0], [1, 0], [0, 1]]))
    assert main(["--runs", str(tmp_path), "--out", str(tmp_path / "out"), "--suite", "goals"]) == 0
    text = (tmp_path / "out" / "README.md").read_text()
    assert "## Learnability gates" in text and "Suite `goals`" in text
    # gem - finetune on ACC is 0.5 [0.5, 0.5] (the test above), but ER is missing: not measured
    assert ("| GEM, ER beat finetune | gate | not measured | paired ACC difference, low end > 0 each: gem - finetune "
            "(sequential) 0.50 [0.50, 0.50]; no er row paired with finetune |") in text
    assert "| single-task | gate | not measured | no `single` rows |" in text
    assert "## Learnability gates" not in (write(aggregate(collect([tmp_path])), tmp_path / "plain")[1]).read_text()


def test_libero_columns_are_the_seed_means_of_the_files(tmp_path):
    for s, (f, n, a) in enumerate(((0.2, 0.1, 0.5), (0.4, 0.3, 0.7))):
        res = with_episodes("gem", s, [[0, 0], [1, 1], [1, 1]])
        res["libero"] = {"fwt": f, "nbt": n, "auc": a, "checkpoints": "one per pass"}
        put(tmp_path, res)
    res = with_episodes("finetune", 0, [[0, 0], [1, 0], [0, 1]])
    res["libero"] = {"undefined": "needs a test row after every task of every pass (eval.every_cycle: true)"}
    put(tmp_path, res)
    rows = {r.method: r for r in aggregate(collect([tmp_path]))}
    g = rows["gem"].stats
    assert (g["libero_fwt"].mean, g["libero_nbt"].mean, g["libero_auc"].mean) == pytest.approx((0.3, 0.2, 0.6))
    assert rows["finetune"].stats["libero_fwt"].n_defined == 0
    write(list(rows.values()), tmp_path / "out")
    table = {r["method"]: r for r in _all_columns(tmp_path / "out")}
    assert table["gem"]["LIBERO AUC"].startswith("0.60 [") and table["finetune"]["LIBERO FWT"] == "n/a"


def test_orders_of_one_scene_with_other_tasks_are_two_orders_not_duplicates(tmp_path):
    """The goals suite: one scene, tasks in two orders. Seed 0 of each order is one run of the
    row (not a duplicate), and the gates name each slot scene:task, mapped back per order."""
    from llftc_bench.analysis.gates import per_task_plasticity
    for tasks, R in ((["mug", "light"], [[0, 0], [1, 0], [1, 1]]), (["light", "mug"], [[0, 0], [0, 0], [0, 1]])):
        res = with_episodes("single", 0, R)
        res["task_order"], res["tasks"] = ["kitchen_fridge"] * 2, tasks
        res["run"] += "-" + tasks[0]
        put(tmp_path, res)
    (row,) = aggregate(collect([tmp_path]))
    assert row.task_orders == 2 and len(row.seeds) == 2
    # R[j, j]: mug 1 (first order, slot 0) and 1 (second order, slot 1); light 1 and 0
    got = {t: iv.value for t, iv in per_task_plasticity(row).items()}
    assert got == {"kitchen_fridge:light": pytest.approx(0.5), "kitchen_fridge:mug": pytest.approx(1.0)}


def test_csv_column_names_are_unique():
    """A CSV reader takes the last of two equal names: pi_theta's two-level columns and the
    file metrics of the same name once shadowed each other."""
    from llftc_bench.reports.leaderboard import CSV_COLUMNS
    assert len(CSV_COLUMNS) == len(set(CSV_COLUMNS))
    assert {"theta_acc_mean", "theta_acc_file_mean", "acc_mean"} <= set(CSV_COLUMNS)
