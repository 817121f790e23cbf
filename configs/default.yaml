# The default run: `python -m llftc_bench.run --method gem` loads this preset when no
# --config is given. It finishes in about 40 s on 2 CPU cores (benchmarks/episodes.py
# --memory: 40 s wall with wandb offline); it departs from the
# paper (configs/paper.yaml) only where noted. Fields left out keep the dataclass defaults
# of llftc_bench/config/ (schema.py, sections.py).
method: gem              # the paper's method
protocol: cyclic         # the paper's protocol: every epoch visits all five tasks in order
epochs: 10               # the paper's 10 passes; the whole run takes about 40 s on 2 cores
scenes: [kitchen, kitchen_island, dining, living, studio]   # all five shipped scenes
tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]  # the paper's task
wandb: offline           # log locally; `wandb sync` later, nothing leaves the machine by default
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
  test_episodes: 1       # one test episode per task per test point: the cheapest R and A matrices
  every_cycle: false     # test after each task of the first pass and at the end only
