# The motion-aware behavior network (bayesarb:motion_bn: the paper's plus back_away)
# with wall following, as bayesarb:walls_bn adds it to the paper's: every module of the
# motion network, whatever modules it has, gets the precondition light_free, and
# wall_follow runs alone while the khepera perception reports light_blocked.
extends: bayesarb:motion_bn
name: khepera-motion-walls
description: the motion-aware network plus wall_follow, which runs while the way to the light is blocked
add_preconditions: {"*": [light_free]}
modules:
  - name: wall_follow
    behavior: wall_follow
    preconditions: [light_blocked]
    add: [light_free, avoid_obstacle, reach_goal]
    delete: []
