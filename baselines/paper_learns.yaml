# The reference comparison of suite `paper_learns` (the paper's design under a training budget where
# pi_theta learns, cyclic, 10 passes, docs/suites.md): every method of llftc_bench.methods.METHODS and
# the two baselines, 5 seeds x 2 task orders x the suite's cyclic protocol = 10 x 5 x 2 = 100 runs.
# Reproduce: python -m llftc_bench.compare baselines/paper_learns.yaml   (runs in
# leaderboards/paper_learns/runs/, the leaderboard with its gates and the paper's claims in
# leaderboards/paper_learns/)
suite: paper_learns
preset: configs/suites/paper_learns.yaml
methods: [gem, agem, er, ewc, ewc_online, finetune, joint, single, pi_only, random]
seeds: [0, 1, 2, 3, 4]
protocols: [cyclic]
flags:
  wandb: disabled
