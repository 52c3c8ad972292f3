# a node without states
name: empty-states
nodes:
  - name: rain
    states: []
    cpt: []
