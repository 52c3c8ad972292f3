# The motion-aware behavior network (bayesarb:motion_bn: the paper's plus back_away) with
# wall following, as bayesarb:walls_bn adds it to the paper's: wall_follow runs alone
# while the khepera perception reports light_blocked (in place of nothing and
# near_obstacle, which every module of the motion network needs one of), and is linked
# to no other module, so while the way is free the motion network runs as it is (with pi
# scaled by n/(n+1), which the motion-walls arm does).
extends: bayesarb:motion_bn
name: khepera-motion-walls
description: the motion-aware network plus wall_follow, which runs alone while the way to the light is blocked
modules:
  - name: wall_follow
    behavior: wall_follow
    preconditions: [light_blocked]
    add: [light_free]
    delete: []
