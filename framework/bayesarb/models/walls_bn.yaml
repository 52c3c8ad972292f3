# The paper's behavior network (bayesarb:paper_bn) with a fifth module, wall_follow (the
# Bug family's boundary following, docs/robot-kit.md). It needs the khepera perception's
# light_blocked / light_free propositions (perception_params: {light_blocked: true}):
# while the light is blocked, follow_light and go_straight cannot run (they need
# light_free) and wall_follow takes the robot along the boundary; the paper's turns keep
# their preconditions, so an obstacle coming near (a moving robot) is still avoided as in
# the paper. Once the way is free the paper's modules arbitrate as before (wall_follow
# sits idle; the network's activations are normalised over five modules instead of four).
extends: bayesarb:paper_bn
name: khepera-walls
description: the paper's network plus wall_follow, which runs while the way to the light is blocked
modules:
  - name: follow_light
    behavior: follow_light
    preconditions: [near_light, nothing, light_free]
    add: [reach_goal]
    delete: [shade_area]
  - name: go_straight
    behavior: go_straight
    preconditions: [nothing, light_free]
    add: [reach_goal, avoid_obstacle, near_light, near_obstacle]
    delete: []
  - name: wall_follow
    behavior: wall_follow
    preconditions: [light_blocked]
    add: [light_free, avoid_obstacle, reach_goal]
    delete: []
