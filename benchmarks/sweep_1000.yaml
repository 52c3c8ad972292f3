# The benchmark sweep of benchmarks/bench_sweep.py: the head-on case at five speeds of
# the oncoming robot, both arms, 100 trials each (5 x 2 x 100 = 1,000 cheap trials).
name: bench-1000
scenario: ../scenarios/head_on.yaml
trials: 100
seed: 15
grid:
  moving_obstacles[0].speed: {from: 0.03, to: 0.07, num: 5}
