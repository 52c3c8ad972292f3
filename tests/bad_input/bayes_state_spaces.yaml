# a state name with a trailing space: the command line strips it, so --evidence could never give it
name: sp
nodes:
  - {name: a, states: ["near ", far], cpt: [0.5, 0.5]}
