# a CPT of words
name: words
nodes:
  - {name: a, states: [t, f], cpt: [half, half]}
