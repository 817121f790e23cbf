# Suite `rooms` (docs/suites.md): pick up the apple in the five rooms, one after the other
# (domain-incremental). pi_theta sees what a robot would (features: egocentric), so one network
# can solve every room. Dining is its variant with the apple on the sideboard (the shipped
# dining.yaml keeps it in the closed fridge, a dead task for pi).
description: "domain-incremental learning: one network, five rooms that look different to the same egocentric sensors"   # its row in the suites tables (python -m llftc_bench.cli.suite_tables; not a setting of a run)
method: gem
protocol: sequential
epochs: 40               # training episodes per task (sequential); single-task pi_theta (finetune, seed 1000): kitchen 0.2 at 8, 1.0 at 20; kitchen_island 0.3 at 20, 0.8 at 40
scenes: [kitchen, kitchen_island, configs/scenes/variants/dining_sideboard.yaml, living, configs/scenes/variants/studio_desk.yaml]
tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
wandb: disabled
checkpoint_every: 25    # episodes between checkpoints: each rewrites results.json whole (57 ms; at every episode 28.8 s of a goals run's 98 s trainer loop under cProfile); a crash loses at most 25 episodes
env:
  navigation: teleport
  grasp: magic
  max_actions: 200
  train_start: lattice
policy:
  initial: rrt_focused    # few random interactions, no head tilts (llftc/initial_policy.py)
  features: egocentric
  optimizer: adam
  steps: 20
ewc:
  lambda: 10            # EWC's and online EWC's penalty weight, chosen on validation seeds 1000, 1001 (this preset): python -m llftc_bench.tune --config configs/suites/rooms.yaml --method ewc --param ewc.lambda --values 1,10,100,1000 --seeds 1000,1001 (pi_theta ACC 0.76, 0.81, 0.61, 0.57; baselines/tuning/rooms-ewc-lambda.json)
buffer:
  capacity: 2000         # the paper's 300 kept too few pairs of each episode for pi_theta to learn from lattice starts
  per_task: true         # 2000 of EACH task: shared, the first two tasks' pairs filled it and a later task kept a few dozen of its own (single-task pi_theta on the last task of a goals order: 0.0-0.4, the same task first: 1.0)
eval:
  test_episodes: 10
  side_rows: none       # pi_theta alone: the suite measures the learned policy (the LLfTC test is the paper suite's)
  max_actions: 150      # test budget: pi_theta's successes took at most 174 actions, mean 63, in the single-task validation runs (seed 1000)
  start: lattice
  escape_loops: true    # at a repeated state pi_theta takes its next-best verb (an episode's tabu memory): single-task pi_theta on validation seed 1000, rooms 0.7/0.4/0.3/0.9/0.8 with the plain cut, 0.8/0.6/0.9/1.0/0.8 with it; goals' mug_to_counter 0.2 -> 0.7; untrained nets stay at 0.1/0/0/0/0
# the suite's task orders, the runs of its sweep file (baselines/rooms.yaml; not a setting of a run)
orders:
  default:
    scenes: [kitchen, kitchen_island, configs/scenes/variants/dining_sideboard.yaml, living, configs/scenes/variants/studio_desk.yaml]
    tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
  reversed:
    scenes: [configs/scenes/variants/studio_desk.yaml, living, configs/scenes/variants/dining_sideboard.yaml, kitchen_island, kitchen]
    tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
# the suite's leaderboard (python -m llftc_bench.leaderboard --suite NAME; not a setting of a run):
# its column in the README's methods x suites table, the paper's claims, and its learnability
# gates (llftc_bench/analysis/gates.py), each a gate or only reported, with its threshold
leaderboard:
  position: 3
  gates:
    single-task: {kind: gate, min: 0.8}
    joint on top: {kind: gate}
    finetune forgets: {kind: reported}
    GEM, ER beat finetune: {kind: gate}
