# Regression: the paper pen (scenarios/paper.yaml, unchanged) on four trials of
# `bayesarb compare scenarios/paper.yaml --seed 1000` where the motion arm without evade
# is hit by a wandering robot at the flank or rear (`bayesarb run
# scenarios/paper.yaml --arm motion-noevade --seed S` ends in a collision for each S
# below). The motion arm's particle filter predicts the contact and its evade module
# gets out of the way in each.
name: flank-contact
description: The paper pen on four trials where the motion arm without evade is hit by a wandering robot at the flank or rear.
world: kinematic
seed: 2005
arena: {width: 1.0, height: 1.0}
static_obstacles:
  count: 4
  radius: 0.03
  min_gap: 0.12
  region: {x: [0.15, 0.85], y: [0.15, 0.85]}
moving_obstacles:
  - name: obstacle
    count: 2
    motion: wander
    speed: 0.05
goal: {x: 0.9, y: 0.9, radius: 0.12, light_height: 0.5}
robot:
  start: {x: [0.08, 0.5], y: [0.08, 0.5]}
  max_speed: 0.1
noise: 0.05
time_limit: 60
control_step: 0.1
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
expect:
  arm: motion
  seeds: [1331018375, 2055447441, 1584741741, 2019768545]
  outcome: success
  behaviors_present: [evade]
