# The paper's behavior network (bayesarb:paper_bn) with a fifth module, wall_follow (the
# Bug family's boundary following, docs/robot-kit.md). It needs the khepera perception's
# light_blocked / light_free propositions (perception_params: {light_blocked: true}):
# while the light is blocked only wall_follow can run; once the way to the light is
# free the paper's four modules arbitrate exactly as in the paper.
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
