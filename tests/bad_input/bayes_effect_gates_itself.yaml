# an effect gated on its own node: only the module of the gate's state could ever get the bias
name: effect
nodes:
  - {name: turn, states: [turn_left, turn_right], cpt: [0.5, 0.5]}
effects:
  - node: turn
    gate: {turn: turn_left}
    behaviors: {turn_left: turn_left, turn_right: turn_right}
