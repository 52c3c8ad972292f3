# valid: a merge key (<<) shares the obstacles' settings
name: merge
seed: 1
static_obstacles: {radius: 0.03, positions: [[0.5, 0.5]]}
moving_obstacles:
  - &obstacle {name: one, motion: straight, speed: 0.05, start: {x: 0.7, y: 0.3, heading: 3.14159}}
  - {<<: *obstacle, name: two, start: {x: 0.3, y: 0.7, heading: 0.0}}
goal: {x: 0.9, y: 0.9, radius: 0.1}
robot:
  start: {x: 0.1, y: 0.1, heading: 0.0}
time_limit: 5
controller:
  behavior_network: bn.yaml
  bayesian_network: bayes_yes_no.yaml
