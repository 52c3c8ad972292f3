# The motion-noevade arm's Bayesian network (bayesarb:motion_walls_bayes) told about the evade
# behavior: after an evade tick the nodes that read previous_behavior behave as after
# none (as after back_away).
extends: bayesarb:motion_walls_bayes
name: khepera-motion-evade
add_states:
  previous_behavior: {evade: none}
