# preconditions must be a list
name: pre
goals: {reach_goal: 1.0}
modules:
  - {name: go_straight, preconditions: nothing, add: [reach_goal]}
