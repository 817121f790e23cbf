# Dining room as configs/scenes/dining.yaml, but the apple lies on the sideboard (a suite
# variant: in dining.yaml the apple is inside the closed fridge, which the initial policy pi
# opens only by chance from the few lattice points in front of the door and then rarely
# reaches: 0-3 of 10 training episodes succeed; benchmarks/pi_success.py). The default run
# keeps dining.yaml; the `rooms` suite uses this file.
name: dining_sideboard
room: [6.0, 4.0]
furniture:
  - {name: dining_table, kind: table, center: [0.0, 0.0], half_size: [0.8, 0.45], height: 0.75}
  - {name: sideboard, kind: counter, center: [0.0, -1.75], half_size: [1.0, 0.25], height: 0.85}
fridge: {center: [2.65, -1.0], yaw: 180}
light_switch: {position: [-3.0, 1.0], yaw: 0}
objects:
  apple: {support: sideboard, offset: [-0.4, 0.0]}
  mug: {support: sideboard, offset: [0.3, 0.0]}
robot: {position: [-2.0, -0.5], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}
task: pickup_apple
