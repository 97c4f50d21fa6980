# λ near `singular_1` (arm straight up: shoulder, elbow and wrist singular together, rank 3), then through a
# wrist singularity (q5 = 0). UR3e, the exercise's 0.7 rad/s. Into the pose of singular_1 (0-12 s); to
# wrist_a, q5 = -0.25 (12-24 s); to wrist_b, the same arm with q5 = +0.25, so the wrist must pass q5 = 0
# (24-36 s).
# Reproduce: urvel sweep lambda experiments/lambda_wrist.yaml --no-record   (see README.md)
name: lambda_wrist
robot:
  model: ur3e
  joint_velocity_limit: 0.7          # [rad/s]
simulation:
  dt: 0.002                          # [s]
  duration: 36.0                     # [s]
  initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]
controller:
  lambda: 0.05                       # replaced by each swept value
  damping: constant
  weights:
    position: [1.0, 1.0, 1.0]
    orientation: [0.5, 0.5, 0.5]
  velocity_limit: clip
targets:
  wrist_a: {joints: [0.4, -1.4, 1.6, -1.4, -0.25, 0.3]}
  wrist_b: {joints: [0.4, -1.4, 1.6, -1.4, 0.25, 0.3]}
singular:
  singular_1: [0, -pi/2, 0, -pi/2, 0, 0]
  singular_2: [pi/3, 0, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: singular_1}    # into the rank-3 pose
  - {at: 12.0, target: wrist_a}      # out of it
  - {at: 24.0, target: wrist_b}      # a wrist flip through q5 = 0
tolerance: {position: 1.0e-3, orientation: 1.0e-2}
sweep:
  controller.lambda: [0.0, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2]
