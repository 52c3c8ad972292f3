# a waypoint outside the arena: the obstacle would drive into the wall toward it for ever
name: corpus
world: kinematic
seed: 1
arena: {width: 1.0, height: 1.0}
static_obstacles:
  radius: 0.03
  positions: [[0.5, 0.5], [0.3, 0.7]]
moving_obstacles:
  - name: obstacle
    motion: waypoints
    speed: 0.08
    start: {x: 0.7, y: 0.3, heading: 3.14159}
    params: {points: [[0.2, 0.3], [0.5, 1.3]], loop: true}
goal: {x: 0.9, y: 0.9, radius: 0.1}
robot:
  start: {x: 0.1, y: 0.1, heading: 0.0}
  max_speed: 0.12
noise: 0.05
time_limit: 5
controller:
  behavior_network: ok/bn.yaml
  bayesian_network: ok/bayes.yaml
