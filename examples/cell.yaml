# A coverpath robot cell with every key at its default value: the paper's
# set-up (Do & Pham, §III-B). Pass it with `coverpath plan --cell cell.yaml`;
# leave out any key to keep its default. Metres, radians, seconds; frames
# follow REP-103 (x forward, y left, z up). Reference: docs/robot.md.

robot: ur3e                 # ur3e | ur5e | ur10e (Universal Robots' published DH values and limits),
                            # or any 6- or 7-joint arm: {urdf: arm.urdf, srdf: arm.srdf, ...} (docs/robot.md,
                            # examples/cell_urdf_*.yaml)
collision_margin_m: 0.005   # added to every link capsule and to the nozzle

base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # the robot base (DH frame 0) in the world

part:
  position: [0.24, 0.20, 0.08]   # the part's bounding-box bottom centre, in the robot base frame
  rpy: [0, 0, 0]                 # rotation applied to the part first (e.g. [1.5708, 0, 0] stands a y-up mesh upright)
  holder: true                   # a box from z = 0 up to the part's bottom, under its centre
  holder_size: [0.04, 0.04]

# setups: auto              # turn the part over between passes (see cell_setups.yaml); or a list:
# setups:                    #   the part's rotation (in place of part.rpy) and shift per setup
#   - {rpy: [0, 0, 0]}
#   - {rpy: [3.141592653589793, 0, 0], offset: [0, 0, 0], name: upside down}

tool:                        # the nozzle: a cylinder on the flange axis; the TCP is its tip
  length: 0.15
  radius: 0.01

obstacles:                   # in the world frame; [] for none
  - {name: table, box: [1.2, 1.2, 0.05], xyz: [0, 0, -0.025]}
  # - {name: post, cylinder: {radius: 0.05, length: 0.3}, xyz: [0.3, -0.3, 0.15]}
  # - {name: fixture, mesh: fixture.stl, units: mm, xyz: [0.3, 0, 0], rpy: [0, 0, 0]}

theta_r: 1.0471975511965976  # largest angle between a used ray and the proxy normal (pi/3)
rotation_steps: 12           # I in eq. 9: rotations tried about each ray (with free_roll: false)
free_roll: true              # the round nozzle's turn about the jet moves joint 6 only: hold it, one rotation per ray
order_by_joint_time: true    # reorder the viewpoints by the arm's joint time (false: the geodesic tour's order)
dwell_s: 0.5                 # time at each viewpoint (0: the nozzle passes each on the move)
blend_rad: 0.05              # how far a blend may cut a via-point's corner (joint space); 0: stop at every waypoint
speed_scale: 1.0             # (0, 1]: scales every joint's speed and acceleration limit
home: [0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0]
check_step_rad: 0.0174532925199433   # collision checks along motions: at most 1 degree per joint
planner_range_rad: 1.5       # longest step of an OMPL search in joint space (short steps get out of tight corners)
planner_checks: 20000        # collision checks one OMPL search spends before it gives up
planner_time_s: 30.0         # wall-time safety net per OMPL search (its check budget decides, reproducibly)
insertion_searches: 96       # OMPL searches a plan may spend placing viewpoints no quick transition fits in
seed: 1
