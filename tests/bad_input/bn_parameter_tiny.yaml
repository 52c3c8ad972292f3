# a tiny gamma: phi/gamma overflowed and every activation was NaN
name: corpus-bn
parameters: {phi: 20, gamma: 1e-308, delta: 50, pi: 20, theta: 45, xi: 30}
goals: {reach_goal: 1.0, avoid_obstacle: 1.0}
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
