# a module runs a behavior no plugin registers
name: typo
goals: {reach_goal: 1.0}
modules:
  - name: go_straight
    behavior: go_stright
    preconditions: [nothing]
    add: [reach_goal]
