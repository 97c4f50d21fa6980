# A UR5 (example-robot-data URDF, with meshes) aimed at pose targets in every rotation form.
name: ur5_pose_targets
robot:
  model: ur5
  joint_velocity_limit: 0.7
simulation:
  dt: 0.002
  duration: 60.0
  initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]
controller:
  lambda: 0.05
  weights: {position: [1.0, 1.0, 1.0], orientation: [1.0, 1.0, 1.0]}
targets:
  rpy_target: {position: [0.45, 0.2, 0.35], rotation: {rpy: [pi, 0, pi/2]}}
  quaternion_target: {position: [0.5, -0.15, 0.3], rotation: {quaternion: [0, 1, 0, 0]}}
  axis_angle_target: {position: [0.4, 0.3, 0.25], rotation: {axis_angle: {axis: [1, 0, 0], angle: 180deg}}}
  trotm_target: {position: [0.35, 0.1, 0.4], rotation: {sequence: [[z, pi/2], [x, pi]]}}
  matrix_target: {matrix: [[1, 0, 0, 0.45], [0, -1, 0, 0.1], [0, 0, -1, 0.3], [0, 0, 0, 1]]}
schedule:
  - {at: 0.0, target: rpy_target}
  - {at: 12.0, target: quaternion_target}
  - {at: 24.0, target: axis_angle_target}
  - {at: 36.0, target: trotm_target}
  - {at: 48.0, target: matrix_target}
