#pragma once
// ComputeOptCfg's layered graph (Algorithm 2): one layer per kept viewpoint
// in tour order, a node per valid configuration, edge costs between
// consecutive layers and to and from home. Solved exactly by dynamic
// programming, for an open path and for a closed tour with home inserted
// between whichever two consecutive viewpoints make the whole cheapest (every
// rotation of the tour; costs are symmetric, so the direction does not matter).

#include <cstdint>
#include <vector>

namespace coverpath::detail {

struct LayeredGraph {
  std::vector<std::int32_t> sizes;         // nodes per layer
  std::vector<std::vector<double>> home;   // home[k][a]: node a of layer k to or from home
  // step[k][a * sizes[k+1] + b]: node a of layer k to node b of layer k + 1;
  // for a closed tour the last entry goes from the last layer to layer 0.
  std::vector<std::vector<double>> step;
};

struct Route {
  double cost = 0.0;
  std::int32_t first_layer = 0;    // execution starts here (after home), then k + 1, ... cyclically
  std::vector<std::int32_t> node;  // chosen node per layer (indexed by layer)
};

// home → layer 0 → … → last layer → home.
Route best_path(const LayeredGraph& graph);
// The closed tour, leaving home before `first_layer` and returning after the
// layer before it.
Route best_cycle(const LayeredGraph& graph);

}  // namespace coverpath::detail
