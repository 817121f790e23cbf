# Studio as configs/scenes/studio.yaml, but the apple lies on the counter in the west half,
# where the robot starts, and the mug on the desk (a suite variant). The `paper` suite's pi (RRT
# with the paper's one heuristic, training episodes from the layout's pose) had to find the desk
# in the far corner behind the partition: on validation seeds 1000 and 1001 (10 training
# episodes each) it completed 5 of 20 within 200 actions, a dead task, and 17 of 20 here. The
# default run keeps studio.yaml; `paper` uses this file.
name: studio_paper
room: [7.0, 3.5]
furniture:
  - {name: partition, kind: counter, center: [0.0, -0.45], half_size: [0.06, 1.3], height: 1.8, receptacle: false}
  - {name: desk, kind: table, center: [2.6, -1.2], half_size: [0.5, 0.3], height: 0.75}
  - {name: counter, kind: counter, center: [-2.6, 1.45], half_size: [0.8, 0.3], height: 0.9}
fridge: {center: [-3.15, -0.8], yaw: 0}
light_switch: {position: [1.5, 1.75], yaw: -90}
objects:
  apple: {support: counter, offset: [0.6, 0.0]}
  mug: {support: desk, offset: [0.1, 0.0]}
robot: {position: [-2.0, -0.6], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}   # training: start +-0.05 m / +-8.6 deg, objects +-0.05 m; tests: start anywhere on the reachable lattice, objects +-0.15 m (+-0.05 in the fridge)
task: pickup_apple
