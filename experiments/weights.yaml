# Position:orientation weights (K_position = a·I, K_orientation = b·I) on the exercise's three targets,
# UR3e, λ = 0.05, 0.7 rad/s. Far from singularities, so only the weights (and the limit) matter.
# Reproduce: urvel sweep weights experiments/weights.yaml --no-record   (see README.md)
name: weights
robot:
  model: ur3e
  joint_velocity_limit: 0.7          # [rad/s]
simulation:
  dt: 0.002                          # [s]
  duration: 36.0                     # [s]
  initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]
controller:
  lambda: 0.05
  damping: constant
  weights:                           # replaced by each swept pair
    position: [1.0, 1.0, 1.0]
    orientation: [0.5, 0.5, 0.5]
  velocity_limit: clip
targets:
  target_1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
  target_2: {joints: [-0.5, -1.8, 1.9, -1.6, -1.4, 0.6]}
  target_3: {joints: [0.9, -1.0, 1.2, -2.0, -1.7, -0.4]}
schedule:
  - {at: 0.0, target: target_1}
  - {at: 12.0, target: target_2}
  - {at: 24.0, target: target_3}
tolerance: {position: 1.0e-3, orientation: 1.0e-2}
sweep:                               # quoted: YAML would read an unquoted 1:1 as the base-60 number 61
  weights: ['1:0.1', '1:0.25', '1:0.5', '1:1', '1:2', '1:4', '2:1', '4:1']
