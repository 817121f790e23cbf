"""The leaderboard's column headers and legends (:mod:`llftc_bench.cli.leaderboard` writes them)."""
from __future__ import annotations

from llftc_bench.analysis.episode_stats import LATE_MIN

#: the README column of :attr:`~llftc_bench.analysis.leaderboard_rows.Row.ties`
TIES_HEADER = "ACC not told apart from (paired)"
#: the all-columns.md columns of :attr:`~llftc_bench.analysis.leaderboard_rows.Row.tasks` and the tasks learned late
PER_TASK_HEADER = "per task: just trained R[j, j] -> final R[T, j]"
LATE_HEADER = "tasks learned late"

#: the definitions of every column (all-columns.md)
LEGEND = (
    "One row per (method, protocol, config hash, git commit): runs of different configs or code are never "
    "averaged together. `runs`: the row's result files (seeds x task orders). Main columns: pi_theta alone (the "
    "learned policy), ACC, BWT, plasticity (mean "
    "R[j, j]), forgetting and FWT of its summary matrix (the last pass of the cyclic protocol when every "
    "row of it was tested, else rows 0..T), each the mean over runs [90% two-level bootstrap interval: "
    "runs resampled, then test episodes within runs, 2000 resamples], with `test "
    "episodes per cell` episodes each (result files of schema 1 have 1). `runs`: the finished runs averaged; "
    "a row with a run diverged (training loss non-finite or past its bound), unfinished or missing (a seed and "
    "task order another method of its pairing has) says `8 of 10 (1 diverged, 1 missing)` and is sorted after "
    "the complete rows, unranked (`llftc_bench/analysis/run_counts.py`). `ACC - finetune`, `BWT - "
    "finetune`: the paired difference to finetune of the same protocol, commit and config (same seeds "
    "and test episodes), with its interval; `≈`: the interval holds 0, the two cannot be told apart. "
    "`LLfTC - pi`: the LLfTC combined test (Eq. 4) minus pi alone, success of the last row, paired on "
    "the same test seeds. IQM: rliable's interquartile mean of the per-seed pi_theta ACC; P(better "
    "than finetune): rliable's probability of improvement on the per-seed, per-task final success. "
    f"`{TIES_HEADER}`: the methods of the same protocol, commit and config whose paired pi_theta ACC "
    "difference to this row's holds 0 in its interval (every pair bootstrapped as the columns vs finetune). "
    "The columns after those are the per-seed metrics of the file (seed-level bootstrap, 4000 "
    "resamples, seed 0): ACC, BWT, FWT and forgetting are on the success matrix of the method's main "
    "test policy (GEM paper definitions, `llftc_bench/evaluation/metrics.py`; schema 1: LLfTC's combined "
    "test, rows 0..T); mean actions is the mean over "
    "tasks of the final row of the action matrix (failures count at max_actions); action ratio vs pi is "
    "mean actions over pi alone's (below 1: fewer actions); LLfTC tasks completed and LLfTC / pi actions are "
    "LLfTC's final row per run (tasks with success >= 0.5; LLfTC's mean "
    "actions over pi alone's in the same run, attempted actions, failures at the budget; the paper's claims "
    "like for like: section Claims of a paper-suite leaderboard); LIBERO FWT, NBT and AUC are LIBERO's curve "
    "metrics of the main policy (`llftc_bench/evaluation/libero.py`, one checkpoint per pass: defined when a "
    "cyclic run tested every task of every pass, `eval.every_cycle`); wall time and peak memory are each run's "
    "own. `memory`: the shared buffer's capacity (`/task`: of each task) and selection rule "
    "(`llftc_bench/llftc/selection.py`); `kept/offered per task`: per task position of the order, the entries "
    "held at the end over the pairs offered during the run (`buffer_stats`), mean over runs (`n/a`: result files "
    f"without buffer_stats). `{PER_TASK_HEADER}`: pi_theta's success on each task right after its own training "
    "and at the end, means over runs, by task and its position in the order (`pickup_apple@1`: trained first); "
    f"`{LATE_HEADER}`: the tasks whose final success is at least {LATE_MIN} above it (a positive BWT that comes from them is late learning, not memory: "
    "docs/protocol-and-metrics.md). `n/a`: undefined in every run; `(k/n seeds)`: defined in k of n runs only. Sorted by "
    "protocol, then complete rows before incomplete ones, then pi_theta ACC descending. Machine-readable numbers: "
    "`results.csv`."
)

#: the main table's legend (README.md)
MAIN_LEGEND = (
    "pi_theta alone (the learned policy): mean over the finished runs (seeds x task orders) [90% two-level "
    "bootstrap interval: runs, then test episodes, paired across rows]. `runs`: `8 of 10 (1 diverged, 1 missing)` "
    "marks a row with runs lost; it is listed after the complete rows, unranked. `ACC - finetune`: paired difference to finetune on the same seeds and "
    f"test episodes (`≈`: the interval holds 0). `{TIES_HEADER}`: the methods whose paired ACC difference to "
    "this row holds 0. `LLfTC - pi`: the combined test (Eq. 4) minus pi alone, last row. `mean actions`: the "
    "main test policy's final row (failures count at the budget). `memory` and `kept/offered per task` (where the "
    "rows' buffers differ): the buffer's capacity and selection rule, and per task position the entries kept "
    "at the end over the pairs offered. Every column and its definition: "
    "[all-columns.md](all-columns.md); machine-readable: [results.csv](results.csv)."
)


__all__ = ["LATE_HEADER", "LEGEND", "MAIN_LEGEND", "PER_TASK_HEADER", "TIES_HEADER"]
