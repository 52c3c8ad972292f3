# The head-on case over the oncoming robot's speed and the sensor noise: both arms,
# 10 trials per point (2 x 3 x 2 x 10 = 120 trials, about 10 s on two cores).
#   bayesarb sweep scenarios/sweeps/head_on_speed_noise.yaml --out results/sweep-head-on
name: head-on-speed-noise
scenario: ../head_on.yaml
arms: [baseline, proposed]
reference: baseline
trials: 10
seed: 1
grid:
  moving_obstacles[0].speed: {from: 0.03, to: 0.07, num: 3}
  noise: [0.02, 0.08]
