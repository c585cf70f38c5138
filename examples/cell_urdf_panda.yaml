# The demo cell (cell_setups.yaml) with a 7-axis Franka Emika Panda instead
# of the UR3e, read from its URDF (examples/robots/franka_panda.urdf, written
# from Franka's published kinematics): numeric inverse kinematics that
# samples the arm's redundancy (several solutions per pose along its
# self-motion), and collision bodies from the URDF's <collision> shapes.
# Reference: docs/robot.md.

robot:
  urdf: robots/franka_panda.urdf   # relative to this file
  tip_link: flange                 # where the tool is mounted (Franka's panda_link8)
  ik: numeric                      # the only choice for 7 joints
  srdf: robots/franka_panda.srdf   # MoveIt's semantic description: its disabled collision pairs
  max_acceleration: 5.0            # rad/s² for every joint (URDF limits carry none)
home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]   # Franka's "ready" pose: flange down, elbow up
setups: auto
setup_search:
  resting_poses: 6
  turns: 4
  max_setups: 3
