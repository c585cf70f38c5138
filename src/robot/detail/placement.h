#pragma once
// `part.position: auto`: where on the table one setup's part stands. A
// coarse grid over the cell's ring sector, then Nelder–Mead (NLopt) from its
// best; each evaluation weighs the setup's viewpoints with the shared part
// model and gives up as soon as it cannot match the best so far.

#include "configurations.h"

#include <memory>
#include <vector>

namespace coverpath::detail {

// The cell with its holder and the part's pose in it (place_part without
// moving the part's vertices).
struct Placement {
  Cell cell;
  Eigen::Isometry3d part_pose = Eigen::Isometry3d::Identity();
};
Placement placement(const TriMesh& part, const Cell& cell);

// `cell`: the cell in the setup (its own position is the start and the
// comparison); `asked`: the setup's viewpoints.
PlacementResult search_placement(const TriMesh& part, const std::shared_ptr<const PartModel>& model, const Cell& cell,
                                 const RobotOptions& options, const ViewResult& view,
                                 const std::vector<ViewpointRays>& rays, const std::vector<std::uint8_t>& asked);

}  // namespace coverpath::detail
