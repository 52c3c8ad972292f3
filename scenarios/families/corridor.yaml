# Family: a narrow corridor (a pen 1.4 m long, 0.3 m wide) with two robots wandering in it.
name: family-corridor
description: 1.4 x 0.3 m corridor, goal at the far end, two wandering robots at 0.05 m/s.
world: kinematic
seed: 7201
arena: {width: 1.4, height: 0.3}
moving_obstacles:
  - {name: wanderer, count: 2, motion: wander, speed: 0.05}
goal: {x: 1.3, y: 0.15, radius: 0.1, light_height: 0.5}
robot: {start: {x: [0.06, 0.2], y: [0.1, 0.2]}, max_speed: 0.1}
noise: 0.05
time_limit: 60
controller:
  behavior_network: bayesarb:paper_bn
  bayesian_network: bayesarb:paper_bayes
  engine: exact
  dynamics: maes
  perception: khepera
  perception_params:
    near_threshold: 120
    near_sensors: [1, 2, 3, 4]
    near_light_level: 100
    shade_level: 1024
