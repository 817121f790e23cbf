# The reference comparison of suite `budget` (the goals suite under the paper's 300-entry memory over
# all five tasks, configs/suites/budget.yaml): the learning rules at the binding budget with the
# paper's selection rule b, er and gem also with reservoir, joint with its unbounded buffer
# (the upper reference), and a second budget of 1000 entries for the rehearsal methods.
# 5 seeds x 2 task orders x sequential: 6 x 10 + 2 x 10 + 10 = 90 runs, plus 3 x 2 x 2 = 12 at 1000.
# Reproduce: python -m llftc_bench.compare baselines/budget.yaml   (runs in leaderboards/budget/runs/,
# the leaderboard with the suite's gates in leaderboards/budget/)
suite: budget
preset: configs/suites/budget.yaml
methods: [gem, agem, er, ewc, finetune, single]
seeds: [0, 1, 2, 3, 4]
protocols: [sequential]
flags:
  wandb: disabled
variants:
  reservoir:               # the same budget, a uniform sample of every pair offered
    methods: [er, gem]
    flags: {buffer.selection: reservoir}
  unbounded:               # every pair of every task (joint's buffer in every suite): the upper reference
    methods: [joint]
    flags: {buffer.capacity: null}
  budget-1000:             # a second shared budget, two seeds
    methods: [gem, agem, er]
    flags: {buffer.capacity: 1000}
    seeds: [0, 1]
