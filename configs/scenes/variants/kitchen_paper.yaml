# Kitchen as configs/scenes/kitchen.yaml, but the apple lies on the table and the mug on the
# counter (a suite variant). The `paper` suite keeps the paper's pi, RRT with its one heuristic
# (no seeking of the visible apple), whose training episodes start at the layout's pose: on
# validation seeds 1000 and 1001 (10 training episodes each) it completed 4 of 20 within 200
# actions with the apple on the counter across the room, a dead task, and 15 of 20 here. The
# default run keeps kitchen.yaml; `paper` uses this file.
name: kitchen_paper
room: [5.0, 4.0]
furniture:
  - {name: counter, kind: counter, center: [0.0, 1.65], half_size: [1.2, 0.3], height: 0.9}
  - {name: table, kind: table, center: [0.3, -0.4], half_size: [0.45, 0.35], height: 0.75}
fridge: {center: [2.15, 1.2], yaw: 180}
light_switch: {position: [-2.5, -1.0], yaw: 0}
objects:
  apple: {support: table, offset: [-0.2, 0.0]}
  mug: {support: counter, offset: [0.3, 0.0]}
robot: {position: [-1.6, -1.2], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}   # training: start +-0.05 m / +-8.6 deg, objects +-0.05 m; tests: start anywhere on the reachable lattice, objects +-0.15 m (+-0.05 in the fridge)
task: pickup_apple
