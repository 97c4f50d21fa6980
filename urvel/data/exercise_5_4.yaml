# Exercise 5.4: task-space velocity control of a UR3e (the course exercise on task-space control of a UR arm).
# Three goal poses from joint configurations, the exercise's two singular configurations, K = I and
# 0.5·I, λ = 0.05, the 0.7 rad/s safety limit, and a schedule that plays the dashboard's switches.
name: exercise_5_4
robot:
  model: ur3e
  joint_velocity_limit: 0.7          # [rad/s] on every joint: the exercise's safety node
simulation:
  dt: 0.002                          # [s]
  duration: 62.0                     # [s]
  initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]   # well-conditioned (σ_min = 0.122)
controller:
  lambda: 0.05
  damping: constant
  weights:
    position: [1.0, 1.0, 1.0]        # K_position = I
    orientation: [0.5, 0.5, 0.5]     # K_orientation = 0.5·I
  velocity_limit: clip
targets:                             # T_desired_i = forward kinematics of q_config_i
  target_1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
  target_2: {joints: [-0.5, -1.8, 1.9, -1.6, -1.4, 0.6]}
  target_3: {joints: [0.9, -1.0, 1.2, -2.0, -1.7, -0.4]}
singular:
  singular_1: [0, -pi/2, 0, -pi/2, 0, 0]       # arm straight up: rank 3
  singular_2: [pi/3, 0, 0, -pi/2, 0, 0]        # arm stretched horizontally: rank 4
schedule:                            # the dashboard, as a timeline
  - {at: 0.0, target: target_1}
  - {at: 12.0, target: target_2}
  - {at: 24.0, target: target_3}
  - {at: 36.0, target: singular_2}   # drive into a singular pose: watch w and qd
  - {at: 46.0, reset: true}          # the reset switch: all joints to 0 (itself singular)
  - {at: 50.0, reset: false, target: target_1}
tolerance: {position: 1.0e-3, orientation: 1.0e-2}
sweep:
  controller.lambda: [0.0, 0.01, 0.05, 0.1, 0.2]
