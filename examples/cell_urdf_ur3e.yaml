# The demo cell (cell_setups.yaml) with the UR3e read from its URDF
# (examples/robots/ur3e.urdf): the same arm as `robot: ur3e`, with the URDF's
# collision shapes and numeric inverse kinematics (ik: ur3e keeps the closed
# form, after checking that the URDF is that arm). Reference: docs/robot.md.

robot:
  urdf: robots/ur3e.urdf
  ik: numeric
home: [0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0]
setups: auto
setup_search:
  resting_poses: 6
  turns: 4
  max_setups: 3
