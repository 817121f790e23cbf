# Suite `paper_learns` (docs/suites.md): the `paper` suite with a training budget under which
# pi_theta learns more than under the authors' (not to 0.5 on every task: see `policy` below).
# Everything the paper designed stays: 300 pairs shared by the five scenes and kept by the optimality B, Table 1's (x, y, z) features, Eq. 4 at test, pi = rrt_paper, cyclic,
# 10 epochs. Only the optimizer, the gradient steps per update and the learning rate differ
# from `paper` (one SGD step at lr 0.001 per scene visit, the authors' code), chosen on
# validation seeds by single-task pi_theta (`policy` below).
description: "`paper` with the optimizer, steps and learning rate of the best single-task pi_theta on validation seeds: the paper's claim tested where pi_theta learns"   # its row in the suites tables (python -m llftc_bench.cli.suite_tables; not a setting of a run)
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
  initial: rrt_paper
  features: paper
  hidden: [100, 100]
  optimizer: sgd         # optimizer, steps and lr: the best single-task pi_theta ACC of the grid {sgd, adam} x {20, 100} x {0.001, 0.01} on validation seeds 1000, 1001: python -m llftc_bench.tune --config configs/suites/paper.yaml --method single --param policy.optimizer --values sgd,adam --param policy.steps --values 20,100 --param policy.lr --values 0.001,0.01 --seeds 1000,1001 --task-floor 0.5 --output tuning/paper_learns (baselines/tuning/paper_learns-single-optimizer-steps-lr.json). ACC 0.35 (the grid's value nearest the paper's one step, sgd / 20 / 0.001: 0.09); final accuracy per task 0.10, 0.00, 0.55, 0.45, 0.65. No value of the grid reaches 0.5 on every task: kitchen and kitchen_island stay at 0.00-0.15 under all eight, whose pi_theta is trained on the pairs of lowest B the 300 shared entries keep (those nearest the apple) and tested from anywhere on the lattice
  steps: 100
  lr: 0.001
  batch_size: null
buffer:
  capacity: 300
gem:
  memory_strength: 0.5
  eps: 0.001
ewc:
  lambda: 100           # paper's value, not tuned here (only the optimizer, steps and learning rate are)
eval:
  test_episodes: 10
wandb: disabled
checkpoint_every: 25
# the suite's task orders, the runs of its sweep file (baselines/paper_learns.yaml; not a setting of a run)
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
  position: 2
  claims: true
  gates:
    single-task: {kind: reported, min: 0.5}
    joint on top: {kind: gate}
    finetune forgets: {kind: reported}
    GEM, ER beat finetune: {kind: gate}
