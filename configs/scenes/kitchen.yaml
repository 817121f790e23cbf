# Small kitchen: counter along the north wall, a table in the middle, fridge in the
# north-east corner, light switch on the west wall. The apple starts on the counter.
name: kitchen
room: [5.0, 4.0]
furniture:
  - {name: counter, kind: counter, center: [0.0, 1.65], half_size: [1.2, 0.3], height: 0.9}
  - {name: table, kind: table, center: [0.3, -0.4], half_size: [0.45, 0.35], height: 0.75}
fridge: {center: [2.15, 1.2], yaw: 180}
light_switch: {position: [-2.5, -1.0], yaw: 0}
objects:
  apple: {support: counter, offset: [0.3, 0.0]}
  mug: {support: table, offset: [-0.1, 0.1]}
robot: {position: [-1.6, -1.2], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}   # training: start +-0.05 m / +-8.6 deg, objects +-0.05 m; tests: start anywhere on the reachable lattice, objects +-0.15 m (+-0.05 in the fridge)
task: pickup_apple
