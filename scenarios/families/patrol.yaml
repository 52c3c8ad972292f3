# Family: two robots patrolling back and forth across the way to the goal.
name: family-patrol
description: The robot drives east to the goal; two robots patrol north-south across its way.
world: kinematic
seed: 7601
arena: {width: 1.0, height: 1.0}
static_obstacles: {count: 2, radius: 0.03, min_gap: 0.12, region: {x: [0.15, 0.85], y: [0.15, 0.85]}}
moving_obstacles:
  - name: patrol_a
    motion: waypoints
    speed: 0.05
    start: {x: 0.35, y: 0.15, heading: 1.5708}
    params: {points: [[0.35, 0.85], [0.35, 0.15]], loop: true}
  - name: patrol_b
    motion: waypoints
    speed: 0.05
    start: {x: 0.65, y: 0.85, heading: -1.5708}
    params: {points: [[0.65, 0.15], [0.65, 0.85]], loop: true}
goal: {x: 0.92, y: 0.5, radius: 0.1, light_height: 0.5}
robot: {start: {x: [0.05, 0.15], y: [0.3, 0.7], heading: [-0.3, 0.3]}, max_speed: 0.1}
noise: 0.05
time_limit: 60
controller:
  behavior_network: bayesarb:paper_bn
  bayesian_network: bayesarb:paper_bayes
  engine: exact
  dynamics: maes
  perception: khepera
  perception_params:
    near_threshold: 120
    near_sensors: [1, 2, 3, 4]
    near_light_level: 100
    shade_level: 1024
