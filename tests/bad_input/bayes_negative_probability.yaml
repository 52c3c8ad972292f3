# a probability below 0
name: negative
nodes:
  - {name: a, states: [t, f], cpt: [1.2, -0.2]}
