# Suite `long` (docs/suites.md): multi-step tasks, each an ordered list of sub-goals (open
# the fridge, take the apple, put it on the table; ...), learned one after the other. The
# active sub-goal is pi_theta's input (features: goal).
description: "multi-step tasks: chains of sub-goals (open the fridge, take the apple, put it on the table)"   # its row in the suites tables (python -m llftc_bench.cli.suite_tables; not a setting of a run)
method: gem
protocol: sequential
epochs: 40               # training episodes per task (sequential), as in the goals suite; validation seed 1000 (10 test episodes per cell): single-task pi_theta 1.0 on each task, finetune ACC 0.47 (BWT -0.80), gem ACC 1.00
scenes: [configs/scenes/variants/kitchen_fridge_apple.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml]
tasks: [fridge_apple_to_kitchen_table, light_mug_to_counter, fridge_mug_to_counter]
wandb: disabled
checkpoint_every: 25    # episodes between checkpoints: each rewrites results.json whole (57 ms; at every episode 28.8 s of a goals run's 98 s trainer loop under cProfile); a crash loses at most 25 episodes
env:
  navigation: teleport
  grasp: magic
  max_actions: 200
  train_start: lattice
policy:
  initial: rrt_focused    # few random interactions, no head tilts (llftc/initial_policy.py)
  features: goal
  optimizer: adam
  steps: 20
ewc:
  lambda: 10            # EWC's and online EWC's penalty weight, goals' value (chosen there on validation seeds 1000, 1001, see configs/suites/goals.yaml): the same household and features, fixed before long's sweep. Tuned after the sweep on long's own validation seeds 1000, 1001 (python -m llftc_bench.tune --config configs/suites/long.yaml --method ewc --param ewc.lambda --values 1,10,100,1000 --seeds 1000,1001; baselines/tuning/long-ewc-lambda.json): pi_theta ACC 0.85, 0.73, 0.63, 0.57, per seed 0.70/1.00, 0.93/0.53, 0.37/0.90, 0.57/0.57, so the rule would take 1; the committed runs are at 10
buffer:
  capacity: 2000         # the paper's 300 kept too few pairs of each episode for pi_theta to learn from lattice starts
  per_task: true         # 2000 of EACH task: shared, the first two tasks' pairs filled it and a later task kept a few dozen of its own (single-task pi_theta on the last task of a goals order: 0.0-0.4, the same task first: 1.0)
eval:
  test_episodes: 10
  side_rows: none       # pi_theta alone: the suite measures the learned policy (the LLfTC test is the paper suite's)
  max_actions: 150      # test budget, goals' value: pi_theta's successes took at most 143 actions, mean 60, in the gem and finetune validation runs (seed 1000)
  start: lattice
  escape_loops: true    # at a repeated state pi_theta takes its next-best verb (an episode's tabu memory): single-task pi_theta on validation seed 1000, rooms 0.7/0.4/0.3/0.9/0.8 with the plain cut, 0.8/0.6/0.9/1.0/0.8 with it; goals' mug_to_counter 0.2 -> 0.7; untrained nets stay at 0.1/0/0/0/0
# the suite's task orders, the runs of its sweep file (baselines/long.yaml; not a setting of a run)
orders:
  default:
    scenes: [configs/scenes/variants/kitchen_fridge_apple.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml]
    tasks: [fridge_apple_to_kitchen_table, light_mug_to_counter, fridge_mug_to_counter]
  reversed:
    scenes: [configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge_apple.yaml]
    tasks: [fridge_mug_to_counter, light_mug_to_counter, fridge_apple_to_kitchen_table]
# the suite's leaderboard (python -m llftc_bench.leaderboard --suite NAME; not a setting of a run):
# its column in the README's methods x suites table, the paper's claims, and its learnability
# gates (llftc_bench/analysis/gates.py), each a gate or only reported, with its threshold
leaderboard:
  position: 5
  gates:
    single-task: {kind: reported, min: 0.8}
    joint on top: {kind: gate}
    finetune forgets: {kind: reported}
    GEM, ER beat finetune: {kind: gate}
