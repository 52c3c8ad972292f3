# Family: the paper's pen with noisier sensors (10 % of full scale instead of 5 %).
name: family-noisy
description: The paper's scenario with 10 % sensor noise.
world: kinematic
seed: 7401
arena: {width: 1.0, height: 1.0}
static_obstacles: {count: 4, radius: 0.03, min_gap: 0.12, region: {x: [0.15, 0.85], y: [0.15, 0.85]}}
moving_obstacles:
  - {name: obstacle, count: 2, motion: wander, speed: 0.05}
goal: {x: 0.9, y: 0.9, radius: 0.12, light_height: 0.5}
robot: {start: {x: [0.08, 0.5], y: [0.08, 0.5]}, max_speed: 0.1}
noise: 0.10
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
