# Analysis case (paper section 3.2): an obstacle robot comes from the opposite direction.
# It drives west at the paper scenario's obstacle speed (0.05 m/s) along y = 0.5; the
# robot starts with a random lateral offset of up to 6 cm either side (a collision course
# whenever the offset is under the 7 cm sum of the radii), so the right way to turn
# depends on the trial.
name: head-on
description: The robot drives east toward the goal; an obstacle robot drives west toward it.
world: kinematic
seed: 21
arena: {width: 1.0, height: 1.0}
moving_obstacles:
  - name: obstacle
    motion: straight
    speed: 0.05
    start: {x: 0.7, y: 0.5, heading: 3.14159}
goal: {x: 0.92, y: 0.5, radius: 0.1, light_height: 0.5}
robot:
  start: {x: [0.08, 0.14], y: [0.44, 0.56], heading: [-0.1, 0.1]}
  max_speed: 0.1
noise: 0.05
time_limit: 40
controller:
  behavior_network: models/paper_bn.yaml
  bayesian_network: models/paper_bayes.yaml
  engine: exact
  dynamics: maes
  perception: khepera
  perception_params:
    near_threshold: 120        # IR value (about 36 mm) above which a sensor sees an obstacle near
    near_sensors: [1, 2, 3, 4] # the sensors ahead decide near_obstacle / nothing
    near_light_level: 100      # the goal light is sensed across the pen
    shade_level: 1024          # shade_area holds until the goal (the lit area ends the episode)
