# a billion laughs: nine levels of ten aliases each (10^9 nodes when expanded)
lol0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]
lol1: &l1 [*l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0]
lol2: &l2 [*l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1]
lol3: &l3 [*l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2]
lol4: &l4 [*l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3]
lol5: &l5 [*l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4]
lol6: &l6 [*l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5]
lol7: &l7 [*l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6]
lol8: &l8 [*l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7]
description: *l8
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
noise: 0.05
time_limit: 5
controller:
  behavior_network: ok/bn.yaml
  bayesian_network: ok/bayes.yaml
