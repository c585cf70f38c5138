#pragma once
//! \file collision.h
//! Collision checking for the arm in its cell (FCL, Debian's libfcl-dev):
//! link capsules and the nozzle against the obstacles and the part (a BVH
//! built once), self-collision between links that are not neighbours, and —
//! since FCL only tests surfaces — a link or nozzle wholly inside a closed
//! part counts as a collision too.

#include "coverpath/core/tri_mesh.h"
#include "coverpath/robot/cell.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

namespace coverpath {

//! The part's collision structures, built once in the part's own frame and
//! shared by the checkers of every pose it is placed in (the setups).
class PartModel {
 public:
  //! `closed`: the part is watertight, so the inside test applies.
  PartModel(const TriMesh& part, bool closed);
  ~PartModel();
  PartModel(const PartModel&) = delete;
  PartModel& operator=(const PartModel&) = delete;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

class CollisionChecker {
 public:
  //! `part` is in the robot base frame. The options' `part_closed` turns
  //! the inside test on, and `check_step_rad` spaces the checks along a
  //! motion. Throws Error on FCL failure.
  CollisionChecker(const Cell& cell, const TriMesh& part, const RobotOptions& options);
  //! The part as `model` holds it, placed by `part_pose` (part frame → robot
  //! base frame): the queries move into the part's frame, so nothing of the
  //! part is built again.
  CollisionChecker(const Cell& cell, std::shared_ptr<const PartModel> model, const Eigen::Isometry3d& part_pose,
                   const RobotOptions& options);
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  //! True when the arm at q touches anything (thread-safe).
  bool in_collision(const Joints& q) const;
  //! True when the bodies fixed along the flange axis (the nozzle and the
  //! last wrist, solids of revolution about it) touch the obstacles or the
  //! part with the flange at `flange`: then every configuration with that
  //! flange position and axis collides, whatever the IK branch or the
  //! rotation about the axis. A cheap exact pre-test for Algorithm 2.
  bool tool_in_collision(const Eigen::Isometry3d& flange) const;
  //! What the part itself touches: an obstacle (its holder aside) or the
  //! arm's base, or "" when it stands clear.
  std::string part_contact() const;
  //! The first colliding pair at q as "link / thing", or "" when free.
  std::string explain(const Joints& q) const;
  //! True when the straight joint-space motion a → b is free, checked at
  //! steps of at most the options' `check_step_rad` on every joint, both ends included.
  bool motion_free(const Joints& a, const Joints& b) const;
  //! The same at most `step_rad` per joint between checks (coarser than the
  //! planner's: a quick screen, not a proof).
  bool motion_free(const Joints& a, const Joints& b, double step_rad) const;

  std::int64_t checks() const { return checks_.load(); }
  double seconds() const { return 1e-9 * static_cast<double>(nanoseconds_.load()); }
  std::int32_t bodies() const;  //!< link capsules + nozzle

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  mutable std::atomic<std::int64_t> checks_{0};
  mutable std::atomic<std::int64_t> nanoseconds_{0};
};

}  // namespace coverpath
