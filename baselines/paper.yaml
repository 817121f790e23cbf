# The reference comparison of suite `paper` (the paper's setting, cyclic, 10 passes, docs/suites.md): every
# method of llftc_bench.methods.METHODS (single: a fresh network per task, the plasticity ceiling)
# and the two baselines, 5 seeds x 2 task orders x the suite's cyclic protocol = 10 x 5 x 2 = 100 runs.
# Reproduce: python -m llftc_bench.compare baselines/paper.yaml   (runs in leaderboards/paper/runs/,
# the leaderboard with the suite's learnability gates in leaderboards/paper/)
suite: paper
preset: configs/suites/paper.yaml
methods: [gem, agem, er, ewc, ewc_online, finetune, joint, single, pi_only, random]
seeds: [0, 1, 2, 3, 4]
protocols: [cyclic]
flags:
  wandb: disabled
