# a list, not a mapping
- name: corpus
- world: kinematic
