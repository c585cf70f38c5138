#pragma once
// Algorithm 2, lines 1–7: the valid configurations of one viewpoint in one
// placement of the part. Its rays are the view stage's clear candidates
// (the same in every setup, so found once); the arm's tests run per setup,
// the cheap ones first: the nozzle alone, then inverse kinematics, then the
// whole arm.

#include "coverpath/robot/cell.h"
#include "coverpath/robot/collision.h"
#include "coverpath/robot/robot_plan.h"
#include "coverpath/view/viewpoints.h"

#include <Eigen/Geometry>

#include <span>
#include <string>
#include <vector>

namespace coverpath::detail {

// One valid configuration of a viewpoint: a rotation about the ray and an IK branch.
struct Node {
  Joints q;
  double theta = 0.0;
};

// The rays a viewpoint may use, clear for its standoff and within θ_r of its
// proxy normal, in the candidates' order (part frame).
struct ViewpointRays {
  std::vector<ViewRay> rays;
  double standoff_m = 0.0;  // r_s, or a fill-in shot's shorter one
};
ViewpointRays usable_rays(const TriMesh& part, const RayCaster& caster, const CandidateRays& candidates,
                          const Viewpoint& v, double theta_r_rad);

enum class Search {
  kFirst,  // stop at the first valid configuration (is the viewpoint reachable, and how much corrected?)
  kCoarse, // kFirst on every third rotation only: a third of the work where nothing is valid, and
           // what it finds the full search finds too (on the same ray or an earlier one)
  kAll,    // every valid (θ, IK) configuration of the first ray that has one (for the layered graph)
};

struct Reach {
  std::int32_t ray = -1;  // index into ViewpointRays::rays; -1: none usable
  std::vector<Node> nodes;
  std::string reason;     // when ray < 0
};

// The first ray, in order, with a valid configuration, and its
// configurations. `part_pose`: part frame → robot base frame. A numeric
// arm's inverse kinematics starts from `seeds` (neighbouring viewpoints'
// configurations), then from home.
Reach reach(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
            const Eigen::Isometry3d& part_pose, const Viewpoint& v, const ViewpointRays& rays, Search search,
            std::span<const Joints> seeds = {});

// One placement of the part weighed for many viewpoints at once: which it
// reaches (the first valid configuration of each), how much their rays are
// corrected, and how far the arm swings from home to reach them.
struct PoseReach {
  std::vector<double> angle;         // per viewpoint, the ray's correction; < 0: not reached (or not asked)
  std::vector<std::string> reasons;  // per viewpoint not reached
  std::string rejected;              // the arm at home, or the part, collides: nothing was tried
  std::int32_t reached = 0;
  double correction_rad = 0.0;       // summed over those reached
  double swing_s = 0.0;              // summed time metric from home to each first configuration
  bool gave_up = false;              // stopped once it could no longer reach `at_least`
};

// `cell`: the cell in this pose (its holder included); `asked`: the
// viewpoints to weigh (empty: all). With `at_least` > 0, stops as soon as
// fewer than that could still be reached (then only `gave_up` is
// meaningful). Parallel over viewpoints; the same answer for any thread count.
PoseReach reach_in_pose(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                        const Eigen::Isometry3d& part_pose, const ViewResult& view,
                        const std::vector<ViewpointRays>& rays, const std::vector<std::uint8_t>& asked,
                        std::int32_t at_least = 0, Search search = Search::kFirst);

}  // namespace coverpath::detail
