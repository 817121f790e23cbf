# The paper's setting: "Lifelong Learning for Mobile Robot Task Completion" (LLfTC), section 4.1, Table 1.
# Values the paper does not give are marked "not in the paper" with the reference used.
method: gem              # Table 1: "LLfTC GEM Model"
protocol: cyclic         # section 4.1: 10 epochs over all environments
epochs: 10               # Table 1: Epochs 10
scenes: [kitchen, kitchen_island, dining, living, studio]   # Table 1: Num of Tasks 5
tasks: [pickup_apple, pickup_apple, pickup_apple, pickup_apple, pickup_apple]  # Tables 2-3: Pickup Apple Goal
env:
  max_actions: 200       # section 4.2: 200 actions (a 100 s timeout)
  navigation: teleport   # not in the paper (AI2-THOR moves the agent in discrete grid steps)
  grasp: magic           # not in the paper (AI2-THOR's PickupObject attaches the object)
policy:
  initial: rrt           # section 3.3: "a simple RRT with one heuristic"
  features: paper        # Table 1: 3 inputs, the agent's (x, y, z)
  hidden: [100, 100]     # Table 1: 2 layers of 100 hidden nodes
  lr: 0.001              # Table 1: Learning Rate 0.001
  optimizer: sgd         # not in the paper; the GEM reference code it builds on uses plain SGD
  steps: 1               # not in the paper; its code makes one step per scene visit (methods/base.py)
  batch_size: null       # section 3.4: "the GEM model observes all 300 example data points"
buffer:
  capacity: 300          # Table 1: Num of Memories 300
gem:
  memory_strength: 0.5   # Table 1: Memory Strength 0.5
  eps: 0.001             # not in the paper; the GEM reference's QP regularisation
# Loss function: cross-entropy (Table 1) is the only loss llftc_bench.methods trains with.
