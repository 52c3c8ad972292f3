# a huge effect weight: weight times xi overflowed into an infinite bias
name: corpus-bayes
nodes:
  - name: distance_of_obstacles
    states: [approach, go_away]
    cpt: [0.5, 0.5]
  - name: side
    states: [left, right]
    cpt: [0.5, 0.5]
  - name: left_turn
    states: [turn_left, turn_right, no_turn]
    parents: [distance_of_obstacles, side]
    cpt:
      - [[0.1, 0.8, 0.1], [0.8, 0.1, 0.1]]
      - [[0.1, 0.1, 0.8], [0.1, 0.1, 0.8]]
effects:
  - node: left_turn
    gate: {distance_of_obstacles: approach}
    weight: 1e308
    behaviors: {turn_left: turn_left, turn_right: turn_right, no_turn: null}
