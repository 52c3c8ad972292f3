# Family: two robots drifting into the way from either side, meeting ahead of the robot
# (Figure 5's case with a second robot from the other side): the case where the robots
# meet, bounce and come back at the robot from both sides.
name: family-converging
description: The robot drives east; two slower robots from its left and right drift into its way and meet ahead.
world: kinematic
seed: 7801
arena: {width: 1.0, height: 1.0}
moving_obstacles:
  - name: a
    motion: straight
    speed: 0.05
    start: {x: [0.25, 0.4], y: [0.3, 0.42], heading: [0.15, 0.4]}
  - name: b
    motion: straight
    speed: 0.04
    start: {x: [0.25, 0.4], y: [0.58, 0.7], heading: [-0.4, -0.15]}
goal: {x: 0.92, y: 0.5, radius: 0.1, light_height: 0.5}
robot:
  start: {x: [0.08, 0.12], y: [0.48, 0.52], heading: [-0.05, 0.05]}
  max_speed: 0.1
noise: 0.05
time_limit: 40
controller:
  behavior_network: bayesarb:paper_bn
  bayesian_network: bayesarb:paper_bayes
  engine: exact
  dynamics: maes
  perception: khepera
  perception_params:
    near_threshold: 120        # IR value (about 36 mm) above which a sensor sees an obstacle near
    near_sensors: [1, 2, 3, 4] # the sensors ahead decide near_obstacle / nothing
    near_light_level: 100      # the goal light is sensed across the pen
    shade_level: 1024          # shade_area holds until the goal (the lit area ends the episode)
