#pragma once
// ComputeOptCfg (Algorithm 2): one configuration per kept viewpoint, chosen
// over the layered graph in tour order, then unwrapped to the 2π-equivalents
// nearest to each predecessor.

#include "coverpath/robot/cell.h"
#include "configurations.h"

#include <array>
#include <cstdint>
#include <vector>

namespace coverpath::detail {

// The time metric of the layered graph: the longest single-joint trapezoid
// (rest to rest under the speed and acceleration limits), a tight lower
// bound on the synchronised move's duration. Joints whose range spans more
// than a turn are compared by the shorter way round; unwrapping the chosen
// sequence afterwards picks the matching 2π-equivalents.
struct Metric {
  Joints speed, accel;
  std::array<bool, kMaxJoints> wraps{};
  explicit Metric(const Cell& cell);
  double joint_time(int j, double d) const;
  double operator()(const Joints& a, const Joints& b) const;  // the shorter way round
  double exact(const Joints& a, const Joints& b) const;       // as the joints really move
  double slowest(const Joints& distance) const;                // the slowest joint's time over these distances
};

struct Sequence {
  std::vector<std::int32_t> order;  // cluster ids in execution order
  std::vector<Joints> configs;      // their configurations, unwrapped
  std::vector<double> thetas;       // their rotations about the ray
  std::vector<std::int32_t> node;   // their configurations' indices into `nodes`
  double cost = 0.0;                // the graph's optimum (s)
};

// The sequence of `order` in the configurations `node` (indices into
// nodes[cluster]), each unwrapped to the 2π-equivalent quickest from its
// predecessor (home before the first).
Sequence unwrapped_sequence(const Cell& cell, const std::vector<std::int32_t>& order,
                            const std::vector<std::int32_t>& node, const std::vector<std::vector<Node>>& nodes,
                            double cost);

// The 2π-equivalent of q inside the limits that is quickest to reach from `from`.
Joints nearest_equivalent(const ArmModel& robot, const Metric& metric, const Joints& from, const Joints& q);

// `kept`: clusters with configurations, in tour order; `nodes` by cluster id.
// `closed`: the tour is a cycle (home goes in wherever it is cheapest).
Sequence sequence_configurations(const Cell& cell, const std::vector<std::int32_t>& kept,
                                 const std::vector<std::vector<Node>>& nodes, bool closed);

}  // namespace coverpath::detail
