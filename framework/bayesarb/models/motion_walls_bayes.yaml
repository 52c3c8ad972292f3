# The motion-aware Bayesian network (bayesarb:motion_bayes) told about the wall_follow
# behavior, as bayesarb:walls_bayes tells the paper's: after a wall_follow tick the
# nodes that read previous_behavior behave as after go_straight.
extends: bayesarb:motion_bayes
name: khepera-motion-walls
add_states:
  previous_behavior: {wall_follow: go_straight}
