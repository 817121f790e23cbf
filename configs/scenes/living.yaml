# Living room: a sofa against the north wall with a low coffee table in front of it, a
# side table in the south-east corner, a bookshelf on the west wall. The apple is on the
# coffee table.
name: living
room: [5.0, 5.0]
furniture:
  - {name: sofa, kind: sofa, center: [0.0, 2.05], half_size: [1.0, 0.4], height: 0.45}
  - {name: coffee_table, kind: table, center: [0.0, 0.6], half_size: [0.5, 0.3], height: 0.45}
  - {name: side_table, kind: table, center: [1.9, -1.9], half_size: [0.3, 0.3], height: 0.7}
  - {name: bookshelf, kind: counter, center: [-2.3, -0.5], half_size: [0.2, 0.6], height: 1.2, receptacle: false}
fridge: {center: [2.15, 1.6], yaw: 180}
light_switch: {position: [-0.5, -2.5], yaw: 90}
objects:
  apple: {support: coffee_table, offset: [0.2, 0.0]}
  mug: {support: side_table, offset: [0.0, 0.0]}
robot: {position: [-1.2, -1.5], yaw: 45}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}   # training: start +-0.05 m / +-8.6 deg, objects +-0.05 m; tests: start anywhere on the reachable lattice, objects +-0.15 m (+-0.05 in the fridge)
task: pickup_apple
