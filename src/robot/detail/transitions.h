#pragma once
// The transitions of one setup's program: home → viewpoints → home, each leg
// the straight move, a detour or an OMPL search; a viewpoint no leg reaches
// is dropped, and the legs around it are planned again.

#include "coverpath/robot/robot_plan.h"

#include <cstdint>
#include <functional>
#include <vector>

namespace coverpath::detail {

struct Legs {
  std::vector<std::vector<Joints>> waypoints;  // per leg, home → ... → home
  std::vector<std::int32_t> order;              // the viewpoints kept, in execution order
  std::vector<std::int32_t> dropped;            // the viewpoints no transition reached
  TransitionCounts counts;
  bool back_home = true;                        // the last leg returns home
  bool gave_up_searching = false;               // after drops, searches failed so often in a row that the rest got quick transitions only
};

// `order` and `configs`: the sequence (cluster ids, configurations).
// `progress` gets the fraction of the legs connected.
Legs connect_legs(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                  const std::vector<std::int32_t>& order, const std::vector<Joints>& configs,
                  const std::function<void(double)>& progress);

}  // namespace coverpath::detail
