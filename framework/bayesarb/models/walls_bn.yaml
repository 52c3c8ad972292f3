# The paper's behavior network (bayesarb:paper_bn) with a fifth module, wall_follow (the
# Bug family's boundary following, docs/robot-kit.md). It needs the khepera perception's
# light_blocked / light_free propositions (perception_params: {light_blocked: true}):
# while the light is blocked only wall_follow can run (the paper's four modules need
# light_free) and it takes the robot along the boundary; once the way is free the
# paper's modules arbitrate as before (wall_follow sits idle; the network's activations
# are normalised over five modules instead of four, and the extra precondition changes
# the state's share of each, so the paper's scenarios do not run tick for tick alike).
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
  - name: turn_left
    behavior: turn_left
    preconditions: [near_obstacle, shade_area, light_free]
    add: [avoid_obstacle, nothing]
    delete: [near_obstacle]
  - name: turn_right
    behavior: turn_right
    preconditions: [near_obstacle, shade_area, light_free]
    add: [avoid_obstacle, nothing]
    delete: [near_obstacle]
  - name: wall_follow
    behavior: wall_follow
    preconditions: [light_blocked]
    add: [light_free, avoid_obstacle, reach_goal]
    delete: []
