# Constant λ against adaptive damping (Chiaverini 1994: λ_k = λ_max·√(1 − (σ_min/ε)²) below ε, else 0),
# each with the `clip` and the `scale` velocity limit, on the singular path of lambda_singularity.yaml:
# into the pose of `singular_2` (0-12 s), then out to target_1 (12-24 s). UR3e, 0.7 rad/s.
# Reproduce: urvel sweep grid experiments/damping_strategies.yaml --no-record   (see README.md)
name: damping_strategies
robot:
  model: ur3e
  joint_velocity_limit: 0.7          # [rad/s]
simulation:
  dt: 0.002                          # [s]
  duration: 24.0                     # [s]
  initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]
controller:
  lambda: 0.05                       # the constant λ (the adaptive variants ignore it)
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
  - {at: 0.0, target: singular_2}
  - {at: 12.0, target: target_1}
tolerance: {position: 1.0e-3, orientation: 1.0e-2}
sweep:                               # `urvel sweep grid` runs the 3 × 2 combinations
  controller.damping:
    - constant
    - {adaptive: {lambda_max: 0.05, sigma_threshold: 0.05}}
    - {adaptive: {lambda_max: 0.1, sigma_threshold: 0.1}}
  controller.velocity_limit: [clip, scale]
