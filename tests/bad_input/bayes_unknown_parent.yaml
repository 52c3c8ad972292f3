# a misspelt parent
name: parent
nodes:
  - {name: distance, states: [near, far], cpt: [0.5, 0.5]}
  - {name: turn, states: [yes_turn, no_turn], parents: [distanse], cpt: [[0.5, 0.5], [0.5, 0.5]]}
