# a state listed twice
name: dup
nodes:
  - {name: a, states: [t, t], cpt: [0.5, 0.5]}
