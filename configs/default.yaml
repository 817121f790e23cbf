# The default run: `python -m llftc_bench.run --method gem` loads this preset when no
# --config is given. With 12 test episodes per cell and rows per pass it runs 1370 episodes
# (1140 pi_theta tests, 120 LLfTC, 60 pi, 50 training); pi_theta test episodes that cycle are
# cut (eval.cut_loops). Its runs' wall time is the `wall time (s)` column of
# leaderboards/README.md (baselines/reference.yaml). It departs from the paper
# (configs/paper.yaml) only where noted. Fields left out keep the dataclass defaults
# of llftc_bench/config/ (schema.py, sections.py).
method: gem              # the paper's method
protocol: cyclic         # the paper's protocol: every epoch visits all five tasks in order
epochs: 10               # the paper's 10 passes
scenes: [kitchen, kitchen_island, dining, living, studio]   # all five shipped scenes
tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]  # the paper's task
wandb: offline           # log locally; `wandb sync` later, nothing leaves the machine by default
checkpoint_every: 10     # episodes between checkpoints (outside the config hash): each rewrites results.json whole, so one per episode costs a large share of the run
env:
  navigation: teleport   # under 1 ms per move, physical about 10x that (benchmarks/actions.py); both PhysX
  grasp: magic           # 1.5 ms per PickUp; the friction grasp takes ~100 ms and fails in the fridge
  max_actions: 200       # the paper's episode budget, kept so action counts compare with Table 2
policy:
  initial: rrt           # the paper's text (the `random` variant is the paper's code)
  features: default      # (x, y, z, heading): the paper's 3 inputs cannot tell headings apart
  optimizer: adam        # one SGD step at lr 0.001 barely moves an MLP in this short a run
  steps: 20              # gradient steps per update, so 3 epochs are enough to learn something
eval:
  test_episodes: 12      # per cell: a 95% Wilson interval no wider than +-0.25 (12: +-0.246; 10 would give +-0.263)
  every_cycle: false     # rows: after each task of the first and the last pass, and after every pass (eval.pass_rows)
