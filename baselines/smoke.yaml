# A 4-run sweep of the smoke preset for tests (tests/test_compare.py) and timing: its
# numbers mean nothing. 2 methods x 1 seed x 2 task orders x 1 protocol = 4 runs, ~7 s each.
preset: configs/smoke.yaml
methods: [gem, finetune]
seeds: [0]
protocols: [cyclic]
orders:
  default: {scenes: [kitchen, living]}    # tasks left out: the preset's [pickup_apple, pickup_apple]
  reversed: {scenes: [living, kitchen]}
flags:
  wandb: disabled
