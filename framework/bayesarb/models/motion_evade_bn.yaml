# The motion-noevade arm's behavior network (bayesarb:motion_walls_bn) plus evade: it runs alone
# while the khepera-evade perception reports contact_predicted (in place of nothing,
# near_obstacle and light_blocked, which every other module needs one of), and is
# linked to no other module, so while no contact is predicted the motion-noevade network
# runs as it is (with pi scaled by (n-2)/n, which the motion arm does).
extends: bayesarb:motion_walls_bn
name: khepera-motion-evade
description: the motion arm's network plus evade, which runs alone while a tracked robot is predicted to make contact
modules:
  - name: evade
    behavior: evade
    preconditions: [contact_predicted]
    add: [no_contact]
    delete: []
