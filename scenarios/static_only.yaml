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
goal: {x: 0.9, y: 0.9, radius: 0.12}
robot:
  start: {x: [0.08, 0.5], y: [0.08, 0.5]}
  max_speed: 0.12
noise: 0.05
time_limit: 60
controller:
  behavior_network: models/paper_bn.yaml
  bayesian_network: models/paper_bayes.yaml
