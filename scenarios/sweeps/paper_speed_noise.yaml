# The paper's experiment over the wandering robots' speed and the sensor noise: both
# arms, 20 trials per point (3 x 2 points x 2 arms x 20 = 240 trials, about a minute on
# two cores).
#   bayesarb sweep scenarios/sweeps/paper_speed_noise.yaml --out results/sweep-paper
#   bayesarb plot results/sweep-paper
name: paper-speed-noise
scenario: ../paper.yaml
arms: [baseline, proposed]
reference: baseline
trials: 20
seed: 2005
grid:
  moving_obstacles[0].speed: [0.03, 0.05, 0.08]
  noise: [0.02, 0.1]
