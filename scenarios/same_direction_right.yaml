# Analysis case (paper Figure 5): an obstacle robot moving in the same direction as the
# robot, on its right, drifting into its path.
name: same-direction-right
description: A slower obstacle on the robot's right moves east and drifts left across the robot's path.
world: kinematic
seed: 32
arena: {width: 1.0, height: 1.0}
moving_obstacles:
  - name: obstacle
    motion: straight
    speed: 0.05
    start: {x: 0.3, y: 0.4, heading: 0.25}
goal: {x: 0.92, y: 0.5, radius: 0.1}
robot:
  start: {x: [0.08, 0.12], y: [0.48, 0.52], heading: [-0.05, 0.05]}
  max_speed: 0.12
noise: 0.05
time_limit: 40
controller:
  behavior_network: models/paper_bn.yaml
  bayesian_network: models/paper_bayes.yaml
