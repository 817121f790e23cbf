# The smallest real run, for tests and CI: 2 scenes, 1 epoch, short episodes.
# Not a benchmark setting: its numbers mean nothing.
epochs: 1                # one pass over the two tasks
scenes: [kitchen, living]   # two scenes, so there is a past task to forget
tasks: [pickup_apple, pickup_apple]
wandb: disabled          # tests write CSV only
env:
  navigation: teleport   # the fast backend
  max_actions: 30        # short episodes; most fail, which a smoke run does not mind
policy:
  steps: 2               # two gradient steps per update: enough to change the weights
eval:
  test_episodes: 1       # one test episode per task per test point
