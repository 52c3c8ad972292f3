# Analysis case (paper section 3.2): an obstacle robot comes head-on toward the robot.
name: head-on-proposed
description: The robot drives east toward the goal; an obstacle robot drives west straight at it.
world: kinematic
seed: 21
arena: {width: 1.0, height: 1.0}
moving_obstacles:
  - name: obstacle
    motion: straight
    speed: 0.08
    start: {x: 0.62, y: 0.5, heading: 3.14159}
goal: {x: 0.92, y: 0.5, radius: 0.1}
robot:
  start: {x: [0.08, 0.14], y: [0.47, 0.53], heading: [-0.1, 0.1]}
  max_speed: 0.12
noise: 0.05
time_limit: 20
controller:
  behavior_network: ../models/paper_bn.yaml
  bayesian_network: ../models/paper_bayes.yaml
# The paper's claim for this case: with the Bayesian bias the robot turns away in time.
# It does not hold yet (every seed collides, both arms), so this file waits here rather
# than in scenarios/regression/; run it with
#   pytest --bayesarb-scenarios scenarios/pending
expect:
  arm: proposed
  seeds: [0, 1, 2]
  outcome: success
