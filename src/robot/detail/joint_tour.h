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
#include <functional>
#include <unordered_map>
#include <vector>

namespace coverpath::detail {

// What some legs really take, by their two ends' (cluster, configuration):
// a blocked straight move costs its detour. Symmetric; home is cluster -1.
struct LegPrices {
  static constexpr int kNodeBits = 12;  // of a leg end's 32 bits, the configuration's index
  static std::uint64_t key(std::int32_t cluster_a, std::int32_t node_a, std::int32_t cluster_b, std::int32_t node_b);
  static constexpr double kFree = -1.0;     // the straight move is free: it costs the metric's time
  static constexpr double kBlocked = -2.0;  // it is not, and its detour is not priced yet
  // A blocked leg not priced yet costs its metric time plus this (about
  // what a retract-and-approach detour adds).
  static constexpr double kBlockedExtraS = 2.0;
  // The legs checked so far: seconds, kFree or kBlocked (add with record()).
  std::unordered_map<std::uint64_t, double> seconds;
  void record(std::uint64_t key, double value);
  // Neither cluster (home: -1) has a leg that costs more than the metric:
  // no need to look the leg up.
  bool plain(std::int32_t cluster_a, std::int32_t cluster_b) const {
    auto marked = [&](std::int32_t c) {
      const auto i = static_cast<std::size_t>(c + 1);
      return i < dear_.size() && dear_[i];
    };
    return !marked(cluster_a) || !marked(cluster_b);
  }
  // Whether the straight move between two configurations (as the nodes hold
  // them) is free. With it, the search checks every leg a move would add
  // before it takes the move; without it, legs not in `seconds` cost the
  // metric's time.
  std::function<bool(const Joints&, const Joints&)> free;

 private:
  std::vector<std::uint8_t> dear_;  // by cluster + 1: has a leg not kFree
};

struct JointTour {
  Sequence sequence;          // the improved order, its configurations and cost (prices included)
  double seed_cost = 0.0;     // the seed's, priced with everything learnt
  std::int32_t rounds = 0;    // of local search, each ended by the layered graph
  std::int32_t passes = 0;    // each ended by pricing the result's legs
  std::int32_t moves = 0;     // improving moves taken
};

// `seed`: the viewpoints in the geodesic tour's order with the layered
// graph's configurations (`node` filled in). Deterministic and sequential
// apart from the neighbour lists. Never costs more than the seed.
// With `price`: after each pass, `price` prices the result's legs (adding
// them to `prices`) and returns how many it found blocked; while it finds
// any, another pass runs, with `prices.free` checking every leg a move would
// add (at most six passes). Returns the better of the result and the seed,
// both priced with everything learnt. Deterministic for any thread count.
JointTour order_by_joint_time(const Cell& cell, const Sequence& seed, const std::vector<std::vector<Node>>& nodes,
                              LegPrices& prices, const std::function<std::int32_t(const Sequence&)>& price = {});

// The cost of `sequence` (its order and configurations) with these prices.
double priced_cost(const Cell& cell, const Sequence& sequence, const std::vector<std::vector<Node>>& nodes,
                   const LegPrices& prices);

// A lower bound on the moves' time of any program through home and one
// configuration of each of `kept`, in any order. Every stop of a tour has
// two legs, each at least its configuration's quickest to another stop, and
// each leg is counted at both ends: half the sum over stops of the best
// configuration's two quickest legs. Up to kHeldKarpStops stops, also the
// Held–Karp bound (kHeldKarpSteps subgradient steps, `upper` a known
// program's cost for the step size) of the TSP whose leg between two stops
// is the quickest of their configurations' legs; the larger of the two.
constexpr std::size_t kHeldKarpStops = 800;
constexpr int kHeldKarpSteps = 300;
double joint_tour_lower_bound(const Cell& cell, const std::vector<std::int32_t>& kept,
                              const std::vector<std::vector<Node>>& nodes, double upper = 0.0);

}  // namespace coverpath::detail
