# The reference comparison: every method of llftc_bench.methods.METHODS on the default
# preset, 3 seeds x 1 task order x 2 protocols = 10 x 3 x 1 x 2 = 60 runs. The reversed order
# below is left out of the committed sweep only for time (54 runs, before `single` was added, took the time the README
# gives on 2 cores); add it back to average over both orders (the config hash ignores order).
# Reproduce: python -m llftc_bench.compare baselines/reference.yaml   (see baselines/README.md)
# Format: llftc_bench/cli/compare.py (load_sweep). Changing anything here changes the runs'
# config hash (and so their names) except seeds, which only add or drop replicates.
preset: configs/default.yaml     # paths: relative to this file's folder, then the repository root
methods: [gem, finetune, ewc, ewc_online, agem, er, joint, single, pi_only, random]
seeds: [0, 1, 2]
protocols: [cyclic, sequential]
orders:                          # task orders; tasks left out = the preset's tasks
  default:                       # the benchmark's order (configs/default.yaml)
    scenes: [kitchen, kitchen_island, dining, living, studio]
    tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
  # reversed:                    # the same tasks backwards: does a method's ranking depend on the order?
  #   scenes: [studio, living, dining, kitchen_island, kitchen]
  #   tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
flags:                           # passed to every run (dotted config names, as in the preset)
  wandb: disabled                # CSV logs only: 108 offline wandb folders help no one; the leaderboard reads results.json
