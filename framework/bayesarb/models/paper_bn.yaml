# The behavior network of the paper's Figure 1(b) (Min & Cho, section 3.1).
# Links it produces (bayesarb draw bayesarb:paper_bn --out bn.png):
#   follow_light <- go_straight (near_light), the sensor near_light;      -> goal reach_goal
#   go_straight  <- the sensor nothing, turn_left and turn_right (nothing); -> goals reach_goal,
#                   avoid_obstacle, and follow_light (near_light)
#   turn_right   <- the sensors shade_area and near_obstacle, go_straight (near_obstacle);
#                   -> goal avoid_obstacle and go_straight (nothing); turn_left mirrors it.
# The two turns have the same preconditions: the network alone cannot tell which way to
# turn (ties go to the module name first in alphabetical order). Choosing the direction
# is what the Bayesian bias is for. Parameters: docs/models.md.
name: khepera-paper
parameters: {phi: 60, gamma: 70, delta: 50, pi: 20, theta: 15, xi: 30}
goals: {reach_goal: 1.0, avoid_obstacle: 1.0}
protected_goals: []
modules:
  - name: follow_light
    behavior: follow_light
    preconditions: [near_light, nothing]
    add: [reach_goal]
    delete: [shade_area]
  - name: go_straight
    behavior: go_straight
    preconditions: [nothing]
    add: [reach_goal, avoid_obstacle, near_light, near_obstacle]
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
