# The paper's four behaviors plus back_off: when a bumper closes, reverse and turn.
name: khepera-backoff
parameters: {phi: 20, gamma: 70, delta: 50, pi: 20, theta: 45, xi: 30}
goals: {reach_goal: 1.0, avoid_obstacle: 1.0}
protected_goals: []
modules:
  - name: follow_light
    preconditions: [near_light]
    add: [reach_goal]
  - name: go_straight
    preconditions: [nothing]
    add: [near_light, reach_goal, avoid_obstacle]
  - name: turn_left
    preconditions: [near_obstacle, shade_area]
    add: [avoid_obstacle, nothing]
    delete: [near_obstacle]
  - name: turn_right
    preconditions: [near_obstacle, shade_area]
    add: [avoid_obstacle, nothing]
    delete: [near_obstacle]
  - name: back_off
    behavior: back_off
    preconditions: [bumped]
    add: [avoid_obstacle, nothing]
    delete: [bumped, near_obstacle]
