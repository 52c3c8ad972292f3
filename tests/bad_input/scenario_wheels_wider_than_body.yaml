# wheels 1 m apart under a 7 cm body: the turning kinematics of a robot that cannot exist
name: corpus
world: kinematic
seed: 1
arena: {width: 1.0, height: 1.0}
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
  wheel_distance: 1.0
noise: 0.05
time_limit: 5
controller:
  behavior_network: ok/bn.yaml
  bayesian_network: ok/bayes.yaml
