# a node name with "=": --evidence NODE=STATE splits at the first "=", so no evidence could name it
name: eq
nodes:
  - {name: "speed=fast", states: [t, f], cpt: [0.5, 0.5]}
