# Suite `paper` (docs/suites.md): the paper's setting as faithfully as the scenes allow, the
# same values as configs/paper.yaml (its comments cite the paper for each): pi = RRT with the
# paper's one heuristic, Table 1's features (x, y, z) and hyperparameters, cyclic protocol,
# the pick-up-the-apple task in the five scenes. It reproduces Tables 2 and 3 (run.py prints them).
# Departs from configs/paper.yaml: pi is rrt_paper (paper.yaml's rrt also seeks the visible goal
# object, the heuristic the paper dropped); kitchen, dining and studio are variants whose apple
# the paper's pi finds in most training episodes (configs/scenes/variants/*_paper.yaml: in the
# shipped scenes it lay across the room, behind the partition or, in dining.yaml, in the closed
# fridge, so pi completed 4-5 of 20 validation episodes; the paper's apples lie in the open);
# 10 test episodes per cell, no wandb.
description: "the paper's setting: PickUp apple in five rooms, features (x, y, z), cyclic, the paper's pi"   # its row in the suites tables (python -m llftc_bench.cli.suite_tables; not a setting of a run)
method: gem
protocol: cyclic
epochs: 10
scenes: [configs/scenes/variants/kitchen_paper.yaml, kitchen_island, configs/scenes/variants/dining_paper.yaml, living, configs/scenes/variants/studio_paper.yaml]
tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
env:
  max_actions: 200
  navigation: teleport
  grasp: magic
policy:
  initial: rrt_paper      # section 3.3: "a simple RRT with one heuristic" (no goal seek)
  features: paper
  hidden: [100, 100]
  lr: 0.001
  optimizer: sgd
  steps: 1
  batch_size: null
buffer:
  capacity: 300
gem:
  memory_strength: 0.5
  eps: 0.001
ewc:
  lambda: 100           # EWC's and online EWC's penalty weight (the default; the paper has no EWC). Validation seeds 1000, 1001 cannot choose it: python -m llftc_bench.tune --config configs/suites/paper.yaml --method ewc --param ewc.lambda --values 1,10,100,1000 --seeds 1000,1001 gave pi_theta ACC 0.05, 0.05, 0.05, 0.04 (1, 10 and 100 the same on each seed; the tie went to 1; baselines/tuning/paper-ewc-lambda.json): pi_theta does not learn under the training budget of the authors' code (one SGD step at lr 0.001 per scene visit, about 50 in a run), so 100 is kept
# the suites' additions (not in configs/paper.yaml): test cells of 10 episodes from lattice
# starts, no wandb
eval:
  test_episodes: 10
wandb: disabled
checkpoint_every: 25    # episodes between checkpoints: each rewrites results.json whole (57 ms; at every episode 28.8 s of a goals run's 98 s trainer loop under cProfile); a crash loses at most 25 episodes
# the suite's task orders, the runs of its sweep file (baselines/paper.yaml; not a setting of a run)
orders:
  default:
    scenes: [configs/scenes/variants/kitchen_paper.yaml, kitchen_island, configs/scenes/variants/dining_paper.yaml, living, configs/scenes/variants/studio_paper.yaml]
    tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
  reversed:
    scenes: [configs/scenes/variants/studio_paper.yaml, living, configs/scenes/variants/dining_paper.yaml, kitchen_island, configs/scenes/variants/kitchen_paper.yaml]
    tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]
# the suite's leaderboard (python -m llftc_bench.leaderboard --suite NAME; not a setting of a run):
# its column in the README's methods x suites table, the paper's claims, and its learnability
# gates (llftc_bench/analysis/gates.py), each a gate or only reported, with its threshold
leaderboard:
  position: 1
  claims: true
  gates:
    single-task: {kind: reported, min: 0.8}
    joint on top: {kind: gate}
    finetune forgets: {kind: reported}
    GEM, ER beat finetune: {kind: gate}
