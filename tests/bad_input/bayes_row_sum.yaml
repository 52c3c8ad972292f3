# the second row of b's CPT sums to 0.9
name: rows
nodes:
  - {name: a, states: [t, f], cpt: [0.5, 0.5]}
  - {name: b, states: [t, f], parents: [a], cpt: [[0.5, 0.5], [0.4, 0.5]]}
