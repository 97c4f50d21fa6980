# λ against the success rate from random starts near the two singular configurations. UR3e, the
# exercise's 0.7 rad/s with clip. Each start is drawn uniformly within ±0.2 rad (every joint) of
# singular_1 (arm straight up, rank 3) or singular_2 (arm stretched horizontally, rank 4); the arm then
# has 20 s to reach target_1, a well-conditioned pose (σ_min = 0.12). 100 starts × 2 centres × 7 λ = 1400 runs.
# Reproduce: urvel sweep grid experiments/lambda_random_starts.yaml --no-record --jobs 1   (see README.md)
name: lambda_random_starts
robot:
  model: ur3e
  joint_velocity_limit: 0.7          # [rad/s], the exercise's safety node
simulation:
  dt: 0.008                          # [s]: 125 Hz (the CB-series control rate), 2500 steps a run
  duration: 20.0                     # [s]
  initial: singular_1                # replaced by each drawn start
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
  - {at: 0.0, target: target_1}
tolerance: {position: 1.0e-3, orientation: 1.0e-2}
sweep:
  samples: 100
  seed: 1
  simulation.initial: {uniform: {around: [singular_1, singular_2], radius: 0.2}}
  controller.lambda: [0.0, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2]
