# A UR10e (DH-built) with adaptive damping and direction-keeping velocity scaling, driven to the
# stretched singular configuration and back.
name: ur10e_adaptive_scale
robot:
  model: ur10e
  joint_velocity_limit: [0.7, 0.7, 0.7, 1.0, 1.0, 1.0]
simulation:
  dt: 0.002
  duration: 40.0
  initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]
controller:
  lambda: 0.0
  damping: {adaptive: {lambda_max: 0.1, sigma_threshold: 0.05}}
  velocity_limit: scale
targets:
  home: {joints: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]}
  work: {joints: [0.6, -1.3, 1.4, -1.7, -1.5, 0.3]}
singular:
  stretched: [pi/3, 0, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: work}
  - {at: 10.0, target: stretched}
  - {at: 20.0, target: home}
