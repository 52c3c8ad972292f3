# an inner wall from a point to the same point
name: corpus
world: kinematic
seed: 1
arena: {width: 1.0, height: 1.0, walls: [[[0.2, 0.6], [0.4, 0.6]], [[0.6, 0.2], [0.6, 0.2]]]}
static_obstacles:
  radius: 0.03
  positions: [[0.5, 0.5], [0.3, 0.7]]
moving_obstacles:
  - name: obstacle
    motion: straight
    speed: 0.08
    start: {x: 0.7, y: 0.3, heading: 3.14159}
goal: {x: 0.9, y: 0.9, radius: 0.1}
robot:
  start: {x: 0.1, y: 0.1, heading: 0.0}
  max_speed: 0.12
noise: 0.05
time_limit: 5
controller:
  behavior_network: ok/bn.yaml
  bayesian_network: ok/bayes.yaml
