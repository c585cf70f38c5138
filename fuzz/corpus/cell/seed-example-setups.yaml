# The paper's cell (examples/cell.yaml lists every key) with the part turned
# over between passes: the planner weighs the part as the cell places it and
# its most stable resting poses, each turned about the vertical, and keeps the
# fewest that together reach every viewpoint any of them reaches. Each setup
# gets its own trajectory, and the operator's instruction says how to turn the
# part (toolpath.yaml, report.html). `make demo` plans with this file.
# Reference: docs/robot.md.

setups: auto
setup_search:
  resting_poses: 6   # the most stable resting poses weighed
  turns: 4           # turns about the vertical per resting pose (90 degrees apart)
  max_setups: 3      # at most this many are kept
