# unquoted true/false are booleans in YAML, not state names
name: boolean-states
nodes:
  - name: rain
    states: [true, false]
    cpt: [0.2, 0.8]
