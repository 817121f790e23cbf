# Kitchen as configs/scenes/kitchen.yaml, but the fridge stands in the north-east corner facing
# south (a suite variant): in kitchen.yaml the fridge's door sweeps every lattice point from
# which its handle is reachable ("the door would hit the robot"), so no episode can open it
# (benchmarks/pi_success.py: open_fridge 0 of 10). The default run keeps kitchen.yaml (its
# task, the apple on the counter, never opens the fridge); the `goals` and `long` suites use this file.
name: kitchen_fridge
room: [5.0, 4.0]
furniture:
  - {name: counter, kind: counter, center: [0.0, 1.65], half_size: [1.2, 0.3], height: 0.9}
  - {name: table, kind: table, center: [0.3, -0.4], half_size: [0.45, 0.35], height: 0.75}
fridge: {center: [2.15, 1.65], yaw: -90}
light_switch: {position: [-2.5, -1.0], yaw: 0}
objects:
  apple: {support: counter, offset: [0.3, 0.0]}
  mug: {support: table, offset: [-0.1, 0.1]}
robot: {position: [-1.6, -1.2], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}
task: pickup_apple
