# a behavior network without modules
name: empty
goals: {reach_goal: 1.0}
modules: []
