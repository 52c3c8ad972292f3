# a -> b -> c -> a
name: cyclic
nodes:
  - {name: a, states: [t, f], parents: [c], cpt: [[0.5, 0.5], [0.5, 0.5]]}
  - {name: b, states: [t, f], parents: [a], cpt: [[0.5, 0.5], [0.5, 0.5]]}
  - {name: c, states: [t, f], parents: [b], cpt: [[0.5, 0.5], [0.5, 0.5]]}
