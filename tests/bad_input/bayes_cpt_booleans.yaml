# a CPT of booleans: true/false were read as 1 and 0 and validated
name: booleans
nodes:
  - {name: a, states: [t, f], cpt: [true, false]}
