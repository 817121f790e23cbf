# Kitchen with an island in the middle, a counter on the north wall, a small side table
# in the south-west corner and the fridge on the west wall. The apple is on the island.
name: kitchen_island
room: [6.0, 5.0]
furniture:
  - {name: island, kind: counter, center: [0.0, 0.0], half_size: [0.8, 0.4], height: 0.9}
  - {name: counter, kind: counter, center: [0.0, 2.2], half_size: [1.6, 0.3], height: 0.9}
  - {name: side_table, kind: table, center: [-2.3, -1.8], half_size: [0.3, 0.3], height: 0.7}
fridge: {center: [-2.65, 1.0], yaw: 0}
light_switch: {position: [3.0, -1.5], yaw: 180}
objects:
  apple: {support: island, offset: [0.4, -0.1]}
  mug: {support: counter, offset: [-0.8, 0.0]}
robot: {position: [2.0, -1.8], yaw: 90}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}   # training: start +-0.05 m / +-8.6 deg, objects +-0.05 m; tests: start anywhere on the reachable lattice, objects +-0.15 m (+-0.05 in the fridge)
task: pickup_apple
