# an effect maps a state the node does not have
name: effect
nodes:
  - {name: turn, states: [turn_left, turn_right], cpt: [0.5, 0.5]}
effects:
  - node: turn
    behaviors: {turn_lft: turn_left}
