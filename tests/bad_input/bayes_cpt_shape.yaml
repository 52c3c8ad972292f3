# b has two parents of two states each: its CPT needs shape [2, 2, 2]
name: shape
nodes:
  - {name: a, states: [t, f], cpt: [0.5, 0.5]}
  - {name: c, states: [t, f], cpt: [0.5, 0.5]}
  - {name: b, states: [t, f], parents: [a, c], cpt: [[0.5, 0.5], [0.5, 0.5]]}
