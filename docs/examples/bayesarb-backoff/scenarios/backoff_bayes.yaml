# A small Bayesian network for the example: an approaching obstacle makes backing off
# the likely right move, and the bias beta goes to back_off while it is executable.
name: backoff-bias
nodes:
  - name: distance_of_obstacles      # soft evidence from the khepera perception's IR trend
    states: [approach, go_away]
    cpt: [0.5, 0.5]
  - name: back_off_needed
    states: ["yes", "no"]
    parents: [distance_of_obstacles]
    cpt:
      - [0.8, 0.2]                   # approach
      - [0.1, 0.9]                   # go_away
effects:
  - node: back_off_needed
    gate: {distance_of_obstacles: approach}
    behaviors: {"yes": back_off, "no": null}
