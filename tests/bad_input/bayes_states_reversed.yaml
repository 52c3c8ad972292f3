# distance0's states in the other order than the khepera perception's likelihoods [near, far]
name: reversed
nodes:
  - name: distance0
    states: [far, near]
    cpt: [0.5, 0.5]
  - name: left_turn
    states: [turn_left, no_turn]
    parents: [distance0]
    cpt: [[0.1, 0.9], [0.8, 0.2]]
effects:
  - node: left_turn
    behaviors: {turn_left: turn_left, no_turn: null}
