# The behavior network of Min & Cho's Figure 1(b): four behaviors for a Khepera robot
# that must reach a light while avoiding (moving) obstacles.
#
# Links this file produces (the paper's Table 1; draw them with
#   bayesarb draw scenarios/examples/khepera_bn.yaml --out khepera_bn.png):
#   follow_light  <- go_straight (predecessor, near_light), sensor near_light; -> goal reach_goal
#   go_straight   <- turn_left, turn_right (predecessor, nothing), sensor nothing;
#                 -> goals reach_goal, avoid_obstacle; successor -> follow_light (near_light)
#   turn_right    <- sensors shade_area, near_obstacle; -> goal avoid_obstacle;
#                 successor -> go_straight (nothing)
#   turn_left     mirrors turn_right. The two turns delete near_obstacle, a precondition of
#                 each other: a mutual conflictor link, so only the stronger one inhibits and
#                 the Bayesian bias β decides the avoiding direction.
# The figure's arrow "Turn Right <- Go Straight" has no Table 1 link that keeps
# go_straight's successor list as the paper states it ({reach goal, avoid obstacle,
# follow light}); see docs/behavior-network.md.
name: khepera
parameters: {phi: 20, gamma: 70, delta: 50, pi: 20, theta: 45, xi: 30}
goals: {reach_goal: 1.0, avoid_obstacle: 1.0}
protected_goals: []
modules:
  - name: follow_light
    behavior: follow_light
    preconditions: [near_light]
    add: [reach_goal]
    delete: []
  - name: go_straight
    behavior: go_straight
    preconditions: [nothing]
    add: [near_light, reach_goal, avoid_obstacle]
    delete: []
  - name: turn_left
    behavior: turn_left
    preconditions: [near_obstacle, shade_area]
    add: [avoid_obstacle, nothing]
    delete: [near_obstacle]
  - name: turn_right
    behavior: turn_right
    preconditions: [near_obstacle, shade_area]
    add: [avoid_obstacle, nothing]
    delete: [near_obstacle]
