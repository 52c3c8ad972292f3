# Analysis case: static obstacles only (no moving robots), random starts.
name: static-only
description: Walled 1 m pen, 6 random cylinders, no moving obstacles.
world: kinematic
seed: 11
arena: {width: 1.0, height: 1.0}
static_obstacles:
  count: 6
  radius: 0.03
  min_gap: 0.12
  region: {x: [0.15, 0.85], y: [0.15, 0.85]}
goal: {x: 0.9, y: 0.9, radius: 0.12, light_height: 0.5}
robot:
  start: {x: [0.08, 0.5], y: [0.08, 0.5]}
  max_speed: 0.1
noise: 0.05
time_limit: 60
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
