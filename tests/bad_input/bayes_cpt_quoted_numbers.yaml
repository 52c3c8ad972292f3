# a CPT of quoted numbers and booleans: they were converted to 0.5 and 1/0 and validated
name: quoted
nodes:
  - {name: a, states: [t, f], cpt: ['0.5', '0.5']}
