# Regression: static cylinders only, proposed arm (with the Bayesian bias), random starts
# in the lower-left quarter.
name: static-cylinders
description: Three white cylinders between the start area and the goal light; no moving robots.
world: kinematic
seed: 3
arena: {width: 1.0, height: 1.0}
static_obstacles:
  radius: 0.03
  positions: [[0.45, 0.55], [0.6, 0.35], [0.7, 0.7]]
goal: {x: 0.9, y: 0.9, radius: 0.12, light_height: 0.5}
robot:
  start: {x: [0.1, 0.3], y: [0.1, 0.3]}
  max_speed: 0.1
noise: 0.05
time_limit: 20
controller:
  behavior_network: bayesarb:paper_bn
  bayesian_network: bayesarb:paper_bayes
  perception_params: {near_threshold: 120, near_sensors: [1, 2, 3, 4], near_light_level: 100, shade_level: 1024}
# With the Bayesian bias the robot gets round every cylinder to the goal, never touching one.
expect:
  arm: proposed
  trials: 10
  seed: 3
  min_success_rate: 1.0
  max_collisions: 0
  max_time_to_goal_s: 20
