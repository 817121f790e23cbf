# Studio as configs/scenes/studio.yaml, but the desk with the apple stands in the middle of the
# east half, not in its far corner (a suite variant): from lattice starts (the `rooms` suite's
# training and tests) pi found the corner desk in about half of the training episodes within
# 200 actions (benchmarks/pi_success.py: 5 of 10). The robot still has to go around the
# partition from the west half. The default run keeps studio.yaml; the `rooms` suite uses this file.
name: studio_desk
room: [7.0, 3.5]
furniture:
  - {name: partition, kind: counter, center: [0.0, -0.45], half_size: [0.06, 1.3], height: 1.8, receptacle: false}
  - {name: desk, kind: table, center: [1.6, -1.2], half_size: [0.5, 0.3], height: 0.75}
  - {name: counter, kind: counter, center: [-2.6, 1.45], half_size: [0.8, 0.3], height: 0.9}
fridge: {center: [-3.15, -0.8], yaw: 0}
light_switch: {position: [1.5, 1.75], yaw: -90}
objects:
  apple: {support: desk, offset: [0.1, 0.0]}
  mug: {support: counter, offset: [0.2, 0.0]}
robot: {position: [-2.0, -0.6], yaw: 0}
jitter: {position: 0.05, yaw: 8.6, test_objects: 0.15}
task: pickup_apple
