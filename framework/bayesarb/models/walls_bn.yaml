# The paper's behavior network (bayesarb:paper_bn) with a fifth module, wall_follow (the
# Bug family's boundary following, docs/robot-kit.md). It needs the khepera perception's
# light_blocked / light_free propositions (perception_params: {light_blocked: true}):
# every base module gets the precondition light_free (add_preconditions "*"), so while
# the light is blocked only wall_follow can run and it takes the robot along the
# boundary; once the way is free the paper's modules arbitrate as before (wall_follow
# sits idle; the network's activations are normalised over five modules instead of four,
# and the extra precondition changes the state's share of each, so the paper's
# scenarios do not run tick for tick alike).
extends: bayesarb:paper_bn
name: khepera-walls
description: the paper's network plus wall_follow, which runs while the way to the light is blocked
add_preconditions: {"*": [light_free]}
modules:
  - name: wall_follow
    behavior: wall_follow
    preconditions: [light_blocked]
    add: [light_free, avoid_obstacle, reach_goal]
    delete: []
