# Analysis case: an obstacle robot crosses the robot's path from the left.
name: crossing
description: The robot drives east; an obstacle robot drives south across its path.
world: kinematic
seed: 41
arena: {width: 1.0, height: 1.0}
moving_obstacles:
  - name: obstacle
    motion: straight
    speed: 0.08
    start: {x: 0.45, y: 0.85, heading: -1.5708}
goal: {x: 0.92, y: 0.5, radius: 0.1}
robot:
  start: {x: [0.08, 0.14], y: [0.47, 0.53], heading: [-0.1, 0.1]}
  max_speed: 0.12
noise: 0.05
time_limit: 40
controller:
  behavior_network: models/paper_bn.yaml
  bayesian_network: models/paper_bayes.yaml
