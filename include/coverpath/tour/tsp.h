#pragma once
//! \file tsp.h
//! A symmetric TSP solver for the coverage tour (Algorithm 1, line 15) and the
//! Held–Karp 1-tree lower bound that says how far from optimal a tour can be.

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace coverpath {

//! n by n symmetric cost matrix (metres), zero diagonal.
using CostMatrix = Eigen::MatrixXd;

struct TspOptions {
  bool closed = true;            //!< a closed tour; false: an open path
  std::int32_t start = -1;       //!< open path: the node it must start at (-1: any)
  double time_budget_s = 10.0;   //!< iterated local search wall-time cap (a safety net; max_kicks decides)
  std::int64_t max_kicks = -1;   //!< ILS kicks at most (-1: 20·n); the run is deterministic unless the budget cuts it
  std::uint64_t seed = 1;
  std::int32_t neighbours = 12;  //!< candidate list size for 2-opt / Or-opt
};

struct TspResult {
  std::vector<std::int32_t> order;  //!< visiting order, each node once
  double length = 0.0;              //!< sum of matrix entries along the order (closing edge when closed)
  double lower_bound = 0.0;         //!< Held–Karp bound (closed) or its open-path analogue
  double gap_pct = 0.0;             //!< 100·(length / bound − 1), ≥ 0
  std::int64_t kicks = 0;           //!< ILS kicks done
  //! The wall-time budget cut the search (before max_kicks) or the bound
  //! (before its iterations): only then can the result differ between runs.
  bool budget_hit = false;
  double seconds = 0.0;
};

//! 100·(length / bound − 1), 0 without a bound; a tour as long as its bound
//! up to rounding (the two sum the same lengths in another order) gets 0.
double gap_to_bound_pct(double length, double bound);

//! Up to 12 nodes (a dummy included): exact, by dynamic programming. Larger:
//! greedy-edge construction, then 2-opt and Or-opt (segment moves of 1–3
//! nodes, both orientations: the 3-opt "or2opt" family) with neighbour lists
//! and don't-look bits, then iterated local search with double-bridge kicks.
//! An open path is solved as a closed tour through a dummy node.
TspResult solve_tsp(const CostMatrix& cost, const TspOptions& options = {});

//! Held–Karp 1-tree bound by subgradient ascent (closed tour). `upper` is a
//! known tour length, used for the step size. Never above the optimum. Stops
//! after `iterations` steps or `time_budget_s` (each step is O(n²)), so for
//! very large n the bound is weaker and the reported gap larger; `budget_hit`
//! (when given) tells whether the time, not the iterations, ended it.
double held_karp_bound(const CostMatrix& cost, double upper, int iterations = 300, double time_budget_s = 1.0,
                       bool* budget_hit = nullptr);

//! Tour length of `order` on `cost`.
double tour_length(const CostMatrix& cost, const std::vector<std::int32_t>& order, bool closed);

}  // namespace coverpath
