# The reference comparison of suite `goals` (five goal tasks in one household, goal-conditioned, docs/suites.md): every
# method of llftc_bench.methods.METHODS (single: a fresh network per task, the plasticity ceiling)
# and the two baselines, 5 seeds x 2 task orders x the suite's sequential protocol = 10 x 5 x 2 = 100 runs.
# Reproduce: python -m llftc_bench.compare baselines/goals.yaml   (runs in leaderboards/goals/runs/,
# the leaderboard with the suite's learnability gates in leaderboards/goals/)
suite: goals
preset: configs/suites/goals.yaml
methods: [gem, agem, er, ewc, ewc_online, finetune, joint, single, pi_only, random]
seeds: [0, 1, 2, 3, 4]
protocols: [sequential]
orders:
  default:
    scenes: [configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml]
    tasks: [pickup_apple, pickup_mug, open_fridge, light_on, mug_to_counter]
  reversed:
    scenes: [configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml]
    tasks: [mug_to_counter, light_on, open_fridge, pickup_mug, pickup_apple]
flags:
  wandb: disabled
