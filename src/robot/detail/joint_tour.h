#pragma once
// The viewpoints ordered by the arm's own time (issue 15): a generalised
// travelling-salesman tour through home in which each viewpoint is a
// cluster of its valid configurations, and a leg costs the time the joints
// take. Seeded by the geodesic tour's order with the layered graph's
// configurations, then improved by local search: 2-opt and Or-opt moves of
// the order, each Or-opt move of one viewpoint choosing its configuration
// at the new place, and the layered graph re-solved over the new order after
// every round. A leg found blocked costs what its detour takes (`LegPrices`).

#include "coverpath/robot/cell.h"
#include "configurations.h"
#include "sequence.h"

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace coverpath::detail {

// What some legs really take, by their two ends' (cluster, configuration):
// a blocked straight move costs its detour. Symmetric; home is cluster -1.
struct LegPrices {
  static std::uint64_t key(std::int32_t cluster_a, std::int32_t node_a, std::int32_t cluster_b, std::int32_t node_b);
  // Seconds; a negative value: the straight move is free (the metric's time).
  std::unordered_map<std::uint64_t, double> seconds;
};

struct JointTour {
  Sequence sequence;          // the improved order, its configurations and cost (prices included)
  double seed_cost = 0.0;     // the seed's, priced the same way
  std::int32_t rounds = 0;    // of local search, each ended by the layered graph
  std::int32_t moves = 0;     // improving moves taken
};

// `seed`: the viewpoints in the geodesic tour's order with the layered
// graph's configurations (`node` filled in). Deterministic and sequential
// apart from the neighbour lists. Never costs more than the seed.
JointTour order_by_joint_time(const Cell& cell, const Sequence& seed, const std::vector<std::vector<Node>>& nodes,
                              const LegPrices& prices);

// The cost of `sequence` (its order and configurations) with these prices.
double priced_cost(const Cell& cell, const Sequence& sequence, const std::vector<std::vector<Node>>& nodes,
                   const LegPrices& prices);

// A lower bound on the moves' time of any program through home and one
// configuration of each of `kept`, in any order: every stop of a tour has
// two legs, each at least its configuration's quickest to another stop, and
// each leg is counted at both ends, so half the sum over stops of the best
// configuration's two quickest legs.
double joint_tour_lower_bound(const Cell& cell, const std::vector<std::int32_t>& kept,
                              const std::vector<std::vector<Node>>& nodes);

}  // namespace coverpath::detail
