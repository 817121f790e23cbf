# Dining room as variants/dining_sideboard.yaml (the apple on the sideboard), but the apple lies
# at the sideboard's west end and the robot starts 0.3 m further south (a suite variant). The
# `paper` suite's pi (RRT with the paper's one heuristic, training episodes from the layout's
# pose) completed, on validation seeds 1000 and 1001 (10 training episodes each), 5 of 20 within
# 200 actions in dining_sideboard, a dead task, and 12 of 20 here. `paper` uses this file;
# `rooms` keeps dining_sideboard.yaml.
name: dining_paper
room: [6.0, 4.0]
furniture:
  - {name: dining_table, kind: table, center: [0.0, 0.0], half_size: [0.8, 0.45], height: 0.75}
  - {name: sideboard, kind: counter, center: [0.0, -1.75], half_size: [1.0, 0.25], height: 0.85}
fridge: {center: [2.65, -1.0], yaw: 180}
light_switch: {position: [-3.0, 1.0], yaw: 0}
objects:
  apple: {support: sideboard, offset: [-0.9, 0.0]}
  mug: {support: sideboard, offset: [0.3, 0.0]}
robot: {position: [-2.0, -0.8], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}
task: pickup_apple
