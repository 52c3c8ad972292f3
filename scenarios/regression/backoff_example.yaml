# Regression: the example third-party plugin (docs/examples/bayesarb-backoff, installed by
# `make test`) works through the entry point: its perception sees the bumper and its
# back_off behavior runs when the robot is driven at a wall.
name: backoff-example
description: The example plugin's scenario, kept as a regression test.
world: kinematic
seed: 5
arena: {width: 1.0, height: 1.0}
goal: {x: 0.85, y: 0.85, radius: 0.12}
robot:
  start: {x: 0.5, y: 0.1, heading: -1.5708}
  max_speed: 0.12
sensors:
  bumper: {params: {reach: 0.015}}
noise: 0.05
time_limit: 15
controller:
  behavior_network: ../../docs/examples/bayesarb-backoff/scenarios/backoff_bn.yaml
  bayesian_network: ../../docs/examples/bayesarb-backoff/scenarios/backoff_bayes.yaml
  perception: khepera-bumper
expect:
  seeds: [5]
  behaviors_present: [back_off, go_straight]
