#pragma once
// The transitions of one setup's program: home → viewpoints → home, each leg
// the straight move, a detour or an OMPL search; a viewpoint no leg reaches
// is dropped, and the legs around it are planned again.

#include "coverpath/robot/robot_plan.h"
#include "configurations.h"
#include "joint_tour.h"
#include "sequence.h"

#include <cstdint>
#include <functional>
#include <vector>

namespace coverpath::detail {

struct Legs {
  std::vector<std::vector<Joints>> waypoints;  // per leg, home → ... → home
  std::vector<std::int32_t> order;              // the viewpoints kept, in execution order
  std::vector<Joints> configs;                  // their configurations as executed
  std::vector<std::int32_t> node;               // per kept, -1: the sequence's; else the index into its nodes of another it was reached in
  std::vector<std::int32_t> dropped;            // the viewpoints no transition reached
  TransitionCounts counts;
  bool back_home = true;                        // the last leg returns home
  bool gave_up_searching = false;               // after drops, searches failed so often in a row that the rest got quick transitions only
};

// `sequence`: the viewpoints in order with their chosen configurations;
// `nodes`: by cluster id, every valid configuration of each (tried when the
// chosen one is not reached). `progress` gets the fraction of the legs connected.
Legs connect_legs(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                  const Sequence& sequence, const std::vector<std::vector<Node>>& nodes,
                  const std::function<void(double)>& progress);

// The OMPL searches an insertion may spend (`insert_viewpoints` with it
// searches where the quick transitions are blocked): `budget` counts down by
// every search run, and each try's seeds derive from `seed`.
struct InsertionSearch {
  const RobotOptions& options;
  std::uint64_t seed;
  int& budget;
};

// Places each of `which` (by cluster id, with its valid configurations in
// `nodes`) into the program `legs` between two kept neighbours or home: the 8
// cheapest detours by the joints' time metric (64 ranked the short way round,
// then unwrapped), joined by the quick transitions both ways. Sequential, in
// the order given (the same program for any thread count). Adjusts the
// straight and planned counts; returns the viewpoints it could not place.
// With `search`: the 3 cheapest detours only, each leg the quick transition
// or else an OMPL search (the tries in parallel, the cheapest that joins
// both ways taken), while the budget lasts.
std::vector<std::int32_t> insert_viewpoints(const CollisionChecker& checker, const Cell& cell,
                                            const std::vector<std::vector<Node>>& nodes,
                                            const std::vector<std::int32_t>& which, Legs& legs,
                                            const InsertionSearch* search = nullptr);

// Prices the legs of `sequence` (home → … → home) that `prices` lacks or
// holds as kBlocked only: a
// free straight move as free, a blocked one at its quick transition's time
// (rest to rest at each waypoint), and one the quick transitions cannot
// join at the way by home plus kSearchPenaltyS for the search it needs.
// Parallel over legs. Returns how many legs it found blocked.
constexpr double kSearchPenaltyS = 2.0;
// One leg priced so: LegPrices::kFree when the straight move is free.
double leg_seconds(const CollisionChecker& checker, const Cell& cell, const Joints& a, const Joints& b);
std::int32_t price_legs(const CollisionChecker& checker, const Cell& cell, const Sequence& sequence, LegPrices& prices);

}  // namespace coverpath::detail
