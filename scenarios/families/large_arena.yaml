# Family: a larger arena with more obstacles of both kinds.
name: family-large-arena
description: Walled 2 m pen, 12 random cylinders, four wandering robots at 0.05 m/s.
world: kinematic
seed: 7301
arena: {width: 2.0, height: 2.0}
static_obstacles: {count: 12, radius: 0.03, min_gap: 0.12, region: {x: [0.2, 1.8], y: [0.2, 1.8]}}
moving_obstacles:
  - {name: wanderer, count: 4, motion: wander, speed: 0.05}
goal: {x: 1.85, y: 1.85, radius: 0.15, light_height: 1.0}
robot: {start: {x: [0.08, 0.8], y: [0.08, 0.8]}, max_speed: 0.1}
noise: 0.05
time_limit: 120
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
