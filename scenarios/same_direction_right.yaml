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
goal: {x: 0.92, y: 0.5, radius: 0.1, light_height: 0.5}
robot:
  start: {x: [0.08, 0.12], y: [0.48, 0.52], heading: [-0.05, 0.05]}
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
