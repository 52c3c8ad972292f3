# The paper's Bayesian network (bayesarb:paper_bayes), told about the wall_follow
# behavior: after a wall_follow tick the turn nodes behave as after go_straight (the
# robot was driving forwards along the boundary).
extends: bayesarb:paper_bayes
name: min-cho-avoidance-walls
add_states:
  previous_behavior: {wall_follow: go_straight}
