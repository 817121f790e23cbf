# Suite `budget` (docs/suites.md): the `goals` suite (one household, five goal tasks learned one
# after the other, the goal in pi_theta's input) under a memory budget that binds: the paper's
# 300 entries over all tasks instead of 2000 of each. Every other value is goals'. The
# reference comparison (baselines/budget.yaml) ranks the rehearsal methods and the selection
# rules where memory is scarce; joint keeps goals' unbounded buffer as the upper reference.
description: "`goals` under the paper's memory of 300 entries shared by all tasks: the rehearsal methods and selection rules where memory is scarce"   # its row in the suites tables (python -m llftc_bench.cli.suite_tables; not a setting of a run)
method: gem
protocol: sequential
epochs: 40               # training episodes per task (sequential); single-task pi_theta (finetune, seed 1000): pickup_apple 1.0 at 20, mug_to_counter 0.2 at 20, 1.0 at 40
scenes: [configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml]
tasks: [pickup_apple, pickup_mug, open_fridge, light_on, mug_to_counter]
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
  lambda: 10            # EWC's and online EWC's penalty weight, chosen on validation seeds 1000, 1001 (this preset, with buffer.per_task): python -m llftc_bench.tune --config configs/suites/goals.yaml --method ewc --param ewc.lambda --values 1,10,100,1000 --seeds 1000,1001 (pi_theta ACC 0.67, 0.88, 0.40, 0.80; baselines/tuning/goals-ewc-lambda.json). Before per_task, 10,100,1000 gave 0.83, 0.83, 0.59
buffer:
  capacity: 300          # the paper's budget, over all five tasks (goals: 2000 of each, which no task filled)
  per_task: false
  selection: b           # the paper's rule; baselines/budget.yaml also runs reservoir for er and gem
eval:
  test_episodes: 10
  side_rows: none       # pi_theta alone: the suite measures the learned policy (the LLfTC test is the paper suite's)
  max_actions: 150      # test budget: pi_theta's successes took at most 174 actions, mean 63, in the single-task validation runs (seed 1000)
  start: lattice
  escape_loops: true    # at a repeated state pi_theta takes its next-best verb (an episode's tabu memory): single-task pi_theta on validation seed 1000, rooms 0.7/0.4/0.3/0.9/0.8 with the plain cut, 0.8/0.6/0.9/1.0/0.8 with it; goals' mug_to_counter 0.2 -> 0.7; untrained nets stay at 0.1/0/0/0/0
# the suite's task orders, the runs of its sweep file (baselines/budget.yaml; not a setting of a run)
orders:
  default:
    scenes: [configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml]
    tasks: [pickup_apple, pickup_mug, open_fridge, light_on, mug_to_counter]
  reversed:
    scenes: [configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml, configs/scenes/variants/kitchen_fridge.yaml]
    tasks: [mug_to_counter, light_on, open_fridge, pickup_mug, pickup_apple]
# the suite's leaderboard (python -m llftc_bench.leaderboard --suite NAME; not a setting of a run):
# its column in the README's methods x suites table, the paper's claims, and its learnability
# gates (llftc_bench/analysis/gates.py), each a gate or only reported, with its threshold
leaderboard:
  position: 6
  gates:
    single-task: {kind: reported, min: 0.8}
    memory binds: {kind: gate, max: 0.5}
    headroom: {kind: gate, min: 0.05}
    rehearsal told apart: {kind: gate}
    b vs reservoir: {kind: reported}
    finetune forgets: {kind: reported}
    GEM, ER beat finetune: {kind: gate}
