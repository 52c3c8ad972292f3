# Analysis case: an obstacle robot crosses the robot's path from the left, at the paper
# scenario's obstacle speed (0.05 m/s). The robot's start varies along x over 20 cm, so
# the obstacle meets it at every phase: ahead of it, at its flank, or behind it.
name: crossing
description: The robot drives east; an obstacle robot drives south across its path.
world: kinematic
seed: 41
arena: {width: 1.0, height: 1.0}
moving_obstacles:
  - name: obstacle
    motion: straight
    speed: 0.05
    start: {x: 0.45, y: 0.68, heading: -1.5708}
goal: {x: 0.92, y: 0.5, radius: 0.1, light_height: 0.5}
robot:
  start: {x: [0.05, 0.25], y: [0.47, 0.53], heading: [-0.1, 0.1]}
  max_speed: 0.1
noise: 0.05
time_limit: 40
controller:
  behavior_network: models/paper_bn.yaml
  bayesian_network: models/paper_bayes.yaml
  engine: exact
  dynamics: maes
  perception: khepera
  perception_params:
    near_threshold: 120        # IR value (about 36 mm) above which a sensor sees an obstacle near
    near_sensors: [1, 2, 3, 4] # the sensors ahead decide near_obstacle / nothing
    near_light_level: 100      # the goal light is sensed across the pen
    shade_level: 1024          # shade_area holds until the goal (the lit area ends the episode)
