# The demo cell (cell_setups.yaml) with an ABB IRB 120 instead of the UR3e,
# read from its URDF (examples/robots/abb_irb120.urdf, written from ABB's
# published dimensions): numeric inverse kinematics, and collision bodies
# from the URDF's <collision> shapes. Reference: docs/robot.md.

robot:
  urdf: robots/abb_irb120.urdf   # relative to this file
  base_link: base_link           # the default: the URDF's root link
  tip_link: flange               # where the tool is mounted; the default: the one leaf
  ik: numeric                    # or ur3e / ur5e / ur10e: that UR's closed form (the URDF must be that arm)
  max_acceleration: 5.0          # rad/s² for every joint (URDF limits carry none)
home: [0, 0, 0, 0, 1.0, 0]       # wrist bent down, clear of the table
setups: auto
setup_search:
  resting_poses: 6
  turns: 4
  max_setups: 3
