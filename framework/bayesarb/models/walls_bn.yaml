# The paper's behavior network (bayesarb:paper_bn) with a fifth module, wall_follow (the
# Bug family's boundary following, docs/robot-kit.md). It needs the khepera perception's
# light_blocked proposition (perception_params: {light_blocked: true}), which takes the
# place of nothing and near_obstacle while an obstacle holds the robot off the light:
# then every paper module lacks a precondition and only wall_follow can run. wall_follow
# is linked to no other module (its precondition is in no add or delete list, its add
# list in no precondition, it adds no goal), so while the way is free it gets no
# activation and the paper's four modules run as in bayesarb:paper_bn — tick for tick
# when the arm also scales pi by 4/5 (the walls arm does: activations are rescaled to
# mean pi over every module, wall_follow's zero included; docs/models.md).
extends: bayesarb:paper_bn
name: khepera-walls
description: the paper's network plus wall_follow, which runs alone while the way to the light is blocked
modules:
  - name: wall_follow
    behavior: wall_follow
    preconditions: [light_blocked]
    add: [light_free]
    delete: []
