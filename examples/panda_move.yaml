# A Franka Panda move through three via points around its home pose (radians),
# joint names as in franka_ros's panda.urdf: `splinetraj check --limits panda`
# matches them by name; docs/cli.md runs the whole chain on it.
unit: rad
joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
              panda_joint6, panda_joint7]
times: [0.0, 1.5, 3.0, 4.0]
positions:
  - [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  - [0.5, -0.4, 0.3, -1.9, 0.4, 1.9, 1.2]
  - [-0.3, -0.2, -0.4, -1.6, -0.5, 2.3, 0.2]
  - [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
