# A paper-sized example network: 20 nodes, 8 soft-evidence roots (distance0..7).
# Used by the exact engine's benchmark (benchmarks/bench_exact.py) and its tests.
name: avoid-moving-obstacles
description: 'A paper-sized network (20 nodes) in the spirit of Min & Cho: eight IR distance causes, the obstacle''s
  side, position, direction change and approach, and three effect nodes that bias turning. The CPT numbers are illustrative.'
nodes:
- name: distance0
  states: [near, far]
  cpt: [0.5, 0.5]
  description: IR sensor 0 reads an obstacle within reach (soft evidence)
- name: distance1
  states: [near, far]
  cpt: [0.5, 0.5]
  description: IR sensor 1 reads an obstacle within reach (soft evidence)
- name: distance2
  states: [near, far]
  cpt: [0.5, 0.5]
  description: IR sensor 2 reads an obstacle within reach (soft evidence)
- name: distance3
  states: [near, far]
  cpt: [0.5, 0.5]
  description: IR sensor 3 reads an obstacle within reach (soft evidence)
- name: distance4
  states: [near, far]
  cpt: [0.5, 0.5]
  description: IR sensor 4 reads an obstacle within reach (soft evidence)
- name: distance5
  states: [near, far]
  cpt: [0.5, 0.5]
  description: IR sensor 5 reads an obstacle within reach (soft evidence)
- name: distance6
  states: [near, far]
  cpt: [0.5, 0.5]
  description: IR sensor 6 reads an obstacle within reach (soft evidence)
- name: distance7
  states: [near, far]
  cpt: [0.5, 0.5]
  description: IR sensor 7 reads an obstacle within reach (soft evidence)
- name: previous_behavior
  states: [go_straight, turn_left, turn_right, follow_light]
  cpt: [0.25, 0.25, 0.25, 0.25]
- name: left_side
  states: [obstacle, clear]
  parents: [distance0, distance1]
  cpt:
  - [[0.97, 0.03], [0.8, 0.2]]
  - [[0.8, 0.2], [0.05, 0.95]]
- name: front_side
  states: [obstacle, clear]
  parents: [distance2, distance3]
  cpt:
  - [[0.97, 0.03], [0.8, 0.2]]
  - [[0.8, 0.2], [0.05, 0.95]]
- name: right_side
  states: [obstacle, clear]
  parents: [distance4, distance5]
  cpt:
  - [[0.97, 0.03], [0.8, 0.2]]
  - [[0.8, 0.2], [0.05, 0.95]]
- name: rear_side
  states: [obstacle, clear]
  parents: [distance6, distance7]
  cpt:
  - [[0.97, 0.03], [0.8, 0.2]]
  - [[0.8, 0.2], [0.05, 0.95]]
- name: distance_of_obstacles
  states: [approach, go_away]
  parents: [front_side, previous_behavior]
  cpt:
  - [[0.85, 0.15], [0.55, 0.45], [0.55, 0.45], [0.75, 0.25]]
  - [[0.255, 0.745], [0.165, 0.835], [0.165, 0.835], [0.225, 0.775]]
- name: position_of_obstacles
  states: [left, front, right, rear, none]
  parents: [left_side, front_side, right_side, rear_side]
  cpt:
  - - - [[0.2493, 0.2493, 0.2493, 0.2493, 0.0028], [0.3285, 0.3285, 0.3285, 0.0109, 0.0036]]
      - [[0.3285, 0.3285, 0.0109, 0.3285, 0.0036], [0.4813, 0.4813, 0.016, 0.016, 0.0054]]
    - - [[0.3285, 0.0109, 0.3285, 0.3285, 0.0036], [0.4813, 0.016, 0.4813, 0.016, 0.0054]]
      - [[0.4813, 0.016, 0.016, 0.4813, 0.0054], [0.9, 0.03, 0.03, 0.03, 0.01]]
  - - - [[0.0109, 0.3285, 0.3285, 0.3285, 0.0036], [0.016, 0.4813, 0.4813, 0.016, 0.0054]]
      - [[0.016, 0.4813, 0.016, 0.4813, 0.0054], [0.03, 0.9, 0.03, 0.03, 0.01]]
    - - [[0.016, 0.016, 0.4813, 0.4813, 0.0054], [0.03, 0.03, 0.9, 0.03, 0.01]]
      - [[0.03, 0.03, 0.03, 0.9, 0.01], [0.02, 0.02, 0.02, 0.02, 0.92]]
- name: left_object
  states: [front2left, left, rear2left, none]
  parents: [position_of_obstacles, previous_behavior]
  cpt:
  - [[0.3, 0.5, 0.15, 0.05], [0.3, 0.5, 0.15, 0.05], [0.3, 0.5, 0.15, 0.05], [0.3, 0.5, 0.15, 0.05]]
  - [[0.5, 0.1, 0.05, 0.35], [0.5, 0.1, 0.05, 0.35], [0.7, 0.1, 0.02, 0.18], [0.5, 0.1, 0.05, 0.35]]
  - [[0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91]]
  - [[0.05, 0.1, 0.5, 0.35], [0.05, 0.1, 0.5, 0.35], [0.05, 0.1, 0.5, 0.35], [0.05, 0.1, 0.5, 0.35]]
  - [[0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91]]
- name: right_object
  states: [front2right, right, rear2right, none]
  parents: [position_of_obstacles, previous_behavior]
  cpt:
  - [[0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91]]
  - [[0.5, 0.1, 0.05, 0.35], [0.7, 0.1, 0.02, 0.18], [0.5, 0.1, 0.05, 0.35], [0.5, 0.1, 0.05, 0.35]]
  - [[0.3, 0.5, 0.15, 0.05], [0.3, 0.5, 0.15, 0.05], [0.3, 0.5, 0.15, 0.05], [0.3, 0.5, 0.15, 0.05]]
  - [[0.05, 0.1, 0.5, 0.35], [0.05, 0.1, 0.5, 0.35], [0.05, 0.1, 0.5, 0.35], [0.05, 0.1, 0.5, 0.35]]
  - [[0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91], [0.03, 0.03, 0.03, 0.91]]
- name: left_turn
  states: [no_turn, turn_left]
  parents: [right_object, distance_of_obstacles]
  cpt:
  - [[0.15, 0.85], [0.83, 0.17]]
  - [[0.3, 0.7], [0.86, 0.14]]
  - [[0.6, 0.4], [0.92, 0.08]]
  - [[0.95, 0.05], [0.99, 0.01]]
- name: right_turn
  states: [no_turn, turn_right]
  parents: [left_object, distance_of_obstacles]
  cpt:
  - [[0.15, 0.85], [0.83, 0.17]]
  - [[0.3, 0.7], [0.86, 0.14]]
  - [[0.6, 0.4], [0.92, 0.08]]
  - [[0.95, 0.05], [0.99, 0.01]]
- name: go_ahead
  states: ['no', go_straight]
  parents: [position_of_obstacles, distance_of_obstacles]
  cpt:
  - [[0.4, 0.6], [0.2, 0.8]]
  - [[0.95, 0.05], [0.75, 0.25]]
  - [[0.4, 0.6], [0.2, 0.8]]
  - [[0.1, 0.9], [0.05, 0.95]]
  - [[0.2, 0.8], [0.05, 0.95]]
effects:
- node: left_turn
  gate:
    distance_of_obstacles: approach
  behaviors:
    turn_left: turn_left
    no_turn: null
- node: right_turn
  gate:
    distance_of_obstacles: approach
  behaviors:
    turn_right: turn_right
    no_turn: null
- node: go_ahead
  gate:
    distance_of_obstacles: approach
  behaviors:
    go_straight: go_straight
