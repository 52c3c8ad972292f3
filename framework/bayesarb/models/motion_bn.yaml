# The motion-aware model's behavior network: the paper's (bayesarb:paper_bn) plus
# Back Away, a Khepera kit behavior for moving obstacles. It has the turns'
# preconditions and add list, so it competes where a turn would; the motion
# model's Bayesian network (bayesarb:motion_bayes) holds it down (β = -2ξ) unless it
# infers that the nearest obstacle moves and making room is the way out (docs/models.md).
extends: bayesarb:paper_bn
name: khepera-motion
modules:
  - name: back_away
    behavior: back_away
    preconditions: [near_obstacle, shade_area]
    add: [avoid_obstacle]
    delete: []
