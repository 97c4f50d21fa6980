# λ near the elbow+wrist singularity `singular_2` (arm stretched horizontally, rank 4) on the UR3e with the
# exercise's 0.7 rad/s limit. Drive into its pose (0-12 s), then away from it to target_1 (12-24 s).
# Reproduce: urvel sweep lambda experiments/lambda_singularity.yaml --no-record   (see README.md)
name: lambda_singularity
robot:
  model: ur3e
  joint_velocity_limit: 0.7          # [rad/s], the exercise's safety node
simulation:
  dt: 0.002                          # [s]
  duration: 24.0                     # [s]
  initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]   # well-conditioned (σ_min = 0.122)
controller:
  lambda: 0.05                       # replaced by each swept value
  damping: constant
  weights:
    position: [1.0, 1.0, 1.0]
    orientation: [0.5, 0.5, 0.5]
  velocity_limit: clip
targets:
  target_1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
singular:
  singular_1: [0, -pi/2, 0, -pi/2, 0, 0]
  singular_2: [pi/3, 0, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: singular_2}    # into the singular pose
  - {at: 12.0, target: target_1}     # and out of it
tolerance: {position: 1.0e-3, orientation: 1.0e-2}
sweep:
  controller.lambda: [0.0, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2]
