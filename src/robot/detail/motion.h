#pragma once
// The timed motion of one setup's program: each run of legs between stops
// (the viewpoints with a dwell, or only home with dwell_s 0) one
// time-optimal path, its corners blended where the blend is collision-free,
// kept only when it is quicker than stopping at every waypoint.

#include "coverpath/robot/collision.h"
#include "coverpath/robot/robot_options.h"
#include "coverpath/robot/trajectory.h"

#include <cstdint>
#include <vector>

namespace coverpath::detail {

struct TimedProgram {
  std::vector<TimedMove> moves;
  double rest_to_rest_s = 0.0;     // the same legs stopping at every waypoint
  std::int32_t blended = 0;        // corners blended in the moves
  std::int32_t kept_sharp = 0;     // corners whose blend was found to collide, so the motion stops there
};

// `legs` home → … → home as connect_legs gives them, `viewpoints` the
// cluster at the end of each leg but the last (as time_program).
TimedProgram time_blended(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                          const std::vector<std::vector<Joints>>& legs, const std::vector<std::int32_t>& viewpoints);

}  // namespace coverpath::detail
