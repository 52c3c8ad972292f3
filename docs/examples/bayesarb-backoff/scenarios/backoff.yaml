# The robot starts close to the south wall, facing it; the goal light is behind it.
# Run it:   bayesarb run docs/examples/bayesarb-backoff/scenarios/backoff.yaml
# Test it:  pytest --bayesarb-scenarios docs/examples/bayesarb-backoff/scenarios
name: backoff-wall
description: Facing a wall at start; the bumper closes and back_off (this plugin) reverses the robot out.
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
time_limit: 40
controller:
  behavior_network: backoff_bn.yaml
  bayesian_network: backoff_bayes.yaml
  perception: khepera-bumper
