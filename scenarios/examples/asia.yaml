# The "Asia" chest-clinic network (Lauritzen & Spiegelhalter 1988).
name: asia
nodes:
  - name: asia            # a recent visit to Asia
    states: ["yes", "no"]
    cpt: [0.01, 0.99]
  - name: smoke
    states: ["yes", "no"]
    cpt: [0.5, 0.5]
  - name: tub             # tuberculosis
    states: ["yes", "no"]
    parents: [asia]
    cpt: [[0.05, 0.95], [0.01, 0.99]]
  - name: lung            # lung cancer
    states: ["yes", "no"]
    parents: [smoke]
    cpt: [[0.1, 0.9], [0.01, 0.99]]
  - name: bronc           # bronchitis
    states: ["yes", "no"]
    parents: [smoke]
    cpt: [[0.6, 0.4], [0.3, 0.7]]
  - name: either          # tuberculosis or lung cancer (a logical OR)
    states: ["yes", "no"]
    parents: [lung, tub]
    cpt:
      - [[1.0, 0.0], [1.0, 0.0]]
      - [[1.0, 0.0], [0.0, 1.0]]
  - name: xray            # a positive chest X-ray
    states: ["yes", "no"]
    parents: [either]
    cpt: [[0.98, 0.02], [0.05, 0.95]]
  - name: dysp            # dyspnoea
    states: ["yes", "no"]
    parents: [bronc, either]
    cpt:
      - [[0.9, 0.1], [0.8, 0.2]]
      - [[0.7, 0.3], [0.1, 0.9]]
