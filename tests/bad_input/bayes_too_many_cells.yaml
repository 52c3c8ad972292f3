# a node with 20 binary parents: 2^21 CPT cells (the limit is 1,000,000)
name: wide
nodes:
  - {name: p0, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p1, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p2, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p3, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p4, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p5, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p6, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p7, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p8, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p9, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p10, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p11, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p12, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p13, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p14, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p15, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p16, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p17, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p18, states: [a, b], cpt: [0.5, 0.5]}
  - {name: p19, states: [a, b], cpt: [0.5, 0.5]}
  - name: child
    states: [a, b]
    parents: [p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11, p12, p13, p14, p15, p16, p17, p18, p19]
    cpt: []
