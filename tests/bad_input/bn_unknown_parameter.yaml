# a misspelt parameter
name: param
parameters: {thetta: 45}
goals: {reach_goal: 1.0}
modules:
  - {name: go_straight, preconditions: [nothing], add: [reach_goal]}
