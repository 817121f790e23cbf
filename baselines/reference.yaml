# The default preset's comparison (the test protocol's figures): every method of
# llftc_bench.methods.METHODS and the two baselines on configs/default.yaml, 5 seeds x 1 task
# order x the preset's cyclic protocol = 9 x 5 = 45 runs (`single`, one network per task, is in
# the suites' sweeps). The suites' reference comparison is baselines/<suite>.yaml (README.md,
# "Results: methods x suites").
# Reproduce: python -m llftc_bench.compare baselines/reference.yaml   (see baselines/README.md)
# Format: llftc_bench/cli/compare.py (load_sweep). Changing anything here changes the runs'
# config hash (and so their names) except seeds, which only add or drop replicates.
preset: configs/default.yaml     # paths: relative to this file's folder, then the repository root
methods: [gem, finetune, ewc, ewc_online, agem, er, joint, pi_only, random]
seeds: [0, 1, 2, 3, 4]
protocols: [cyclic]
orders:                          # task orders; tasks left out = the preset's tasks
  default:                       # the benchmark's order (configs/default.yaml)
    scenes: [kitchen, kitchen_island, dining, living, studio]
    tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
  # reversed:                    # the same tasks backwards: does a method's ranking depend on the order?
  #   scenes: [studio, living, dining, kitchen_island, kitchen]
  #   tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
flags:                           # passed to every run (dotted config names, as in the preset)
  wandb: disabled                # CSV logs only: 108 offline wandb folders help no one; the leaderboard reads results.json
