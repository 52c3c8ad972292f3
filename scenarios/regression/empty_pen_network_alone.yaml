# Regression: the behavior network alone (beta = 0) reaches the goal light in an empty pen.
name: empty-pen-network-alone
description: No obstacles; the robot starts mid-pen facing the lit corner.
world: kinematic
seed: 0
arena: {width: 1.0, height: 1.0}
goal: {x: 0.9, y: 0.9, radius: 0.12}
robot:
  start: {x: 0.3, y: 0.3, heading: 0.785}
  max_speed: 0.12
noise: 0.05
time_limit: 30
controller:
  behavior_network: bayesarb:paper_bn
expect:
  arm: baseline
  seeds: [0, 1, 2]
  outcome: success
  max_time_to_goal_s: 15
  behaviors_present: [go_straight, follow_light]
  behaviors_absent: [turn_left, turn_right]
