# configs/scenes/variants/kitchen_fridge.yaml with the apple inside the closed fridge, as in
# dining.yaml (a suite variant for the `long` suite's fridge task: dining's fridge opens from
# three lattice points only and pi completes its fridge task in about half of the episodes).
# The fridge stands 0.3 m west of kitchen_fridge.yaml's: there its hinge is at x = 2.50, on the
# east wall, so the open door would lie in the wall and PhysX would push the apple off the shelf
# (a simulator fault; tests/test_suites.py checks that a fridge holding an object opens its door
# inside the room).
name: kitchen_fridge_apple
room: [5.0, 4.0]
furniture:
  - {name: counter, kind: counter, center: [0.0, 1.65], half_size: [1.2, 0.3], height: 0.9}
  - {name: table, kind: table, center: [0.3, -0.4], half_size: [0.45, 0.35], height: 0.75}
fridge: {center: [1.85, 1.65], yaw: -90}
light_switch: {position: [-2.5, -1.0], yaw: 0}
objects:
  apple: {support: fridge, offset: [0.0, 0.0]}
  mug: {support: table, offset: [-0.1, 0.1]}
robot: {position: [-1.6, -1.2], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}
task: pickup_apple
