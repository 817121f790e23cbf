# Dining room: a dining table in the middle, a sideboard on the south wall, the fridge
# on the east wall. The apple starts INSIDE the closed fridge (open it to see it).
name: dining
room: [6.0, 4.0]
furniture:
  - {name: dining_table, kind: table, center: [0.0, 0.0], half_size: [0.8, 0.45], height: 0.75}
  - {name: sideboard, kind: counter, center: [0.0, -1.75], half_size: [1.0, 0.25], height: 0.85}
fridge: {center: [2.65, -1.0], yaw: 180}
light_switch: {position: [-3.0, 1.0], yaw: 0}
objects:
  apple: {support: fridge, offset: [0.0, 0.0]}
  mug: {support: sideboard, offset: [0.3, 0.0]}
robot: {position: [-2.0, -0.5], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}   # training: start +-0.05 m / +-8.6 deg, objects +-0.05 m; tests: start anywhere on the reachable lattice, objects +-0.15 m (+-0.05 in the fridge)
task: pickup_apple
