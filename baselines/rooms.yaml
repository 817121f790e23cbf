# The reference comparison of suite `rooms` (pick up the apple in five rooms, domain-incremental, docs/suites.md): every
# method of llftc_bench.methods.METHODS (single: a fresh network per task, the plasticity ceiling)
# and the two baselines, 5 seeds x 2 task orders x the suite's sequential protocol = 10 x 5 x 2 = 100 runs.
# Reproduce: python -m llftc_bench.compare baselines/rooms.yaml   (runs in leaderboards/rooms/runs/,
# the leaderboard with the suite's learnability gates in leaderboards/rooms/)
suite: rooms
preset: configs/suites/rooms.yaml
methods: [gem, agem, er, ewc, ewc_online, finetune, joint, single, pi_only, random]
seeds: [0, 1, 2, 3, 4]
protocols: [sequential]
flags:
  wandb: disabled
