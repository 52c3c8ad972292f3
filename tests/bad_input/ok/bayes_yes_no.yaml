# valid: unquoted yes/no/on/off state names are the strings written (YAML 1.2)
name: yes-no
nodes:
  - name: raining
    states: [yes, no]
    cpt: [0.3, 0.7]
  - name: lamp
    states: [on, off]
    parents: [raining]
    cpt: [[0.9, 0.1], [0.2, 0.8]]
