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
  kAll,    // every valid (θ, IK) configuration of the first ray that has one (for the layered graph)
};

struct Reach {
  std::int32_t ray = -1;  // index into ViewpointRays::rays; -1: none usable
  std::vector<Node> nodes;
  std::string reason;     // when ray < 0
};

// The first ray, in order, with a valid configuration, and its
// configurations. `part_pose`: part frame → robot base frame.
Reach reach(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
            const Eigen::Isometry3d& part_pose, const Viewpoint& v, const ViewpointRays& rays, Search search);

}  // namespace coverpath::detail
