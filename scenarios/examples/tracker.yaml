name: tracker
temporal:
  carried: [motion, side]
  initial: {motion: [0.6, 0.4]}
nodes:
  - name: motion
    states: [still, moving]
    parents: [motion@prev]
    cpt: [[0.9, 0.1], [0.2, 0.8]]
  - name: side
    states: [left, right]
    parents: [side@prev, motion@prev]
    cpt: [[[0.95, 0.05], [0.3, 0.7]], [[0.05, 0.95], [0.7, 0.3]]]
  - name: seen
    states: [yes, no]
    parents: [motion, side]
    cpt: [[[0.8, 0.2], [0.3, 0.7]], [[0.6, 0.4], [0.1, 0.9]]]
