#pragma once
// Joint-space motion planning around obstacles (OMPL RRTConnect), behind our
// own header so OMPL's headers stay in one translation unit.

#include "coverpath/robot/collision.h"

#include <cstdint>
#include <vector>

namespace coverpath::detail {

struct JointPlan {
  bool solved = false;
  std::vector<Joints> waypoints;  //!< from start to goal, both included, every segment motion_free
  double seconds = 0.0;
  //! RRTConnect joined the trees (the path may still fail the re-check at the checker's step).
  bool found_path = false;
  //! The wall-time safety net, not the check budget, ended a search: only
  //! then may the result differ between runs (a slower or busier machine).
  bool time_limited = false;
};

//! The quickest path through a subsequence of `path`'s waypoints (both ends
//! kept): straight jumps between them where motion_free, each costing its
//! rest-to-rest time under these limits (time_move), the fewest collision
//! checks by trying the quickest jumps first. Consecutive waypoints count as
//! joined. Deterministic.
std::vector<Joints> quickest_shortcut(const CollisionChecker& checker, const std::vector<Joints>& path,
                                     const Joints& max_velocity, const Joints& max_acceleration);

//! RRTConnect from `start` to `goal` inside the joint limits with the
//! checker's validity test, then the quickest shortcut (by time, not joint distance); every segment of the
//! result is re-checked with CollisionChecker::motion_free. Reproducible for a
//! seed (its own sampler; `check_budget` collision checks end a failing search),
//! with RRTConnect steps of at most `range_rad` (L2 in joint space),
//! so searches may run in parallel; `time_s` is only a safety net.
JointPlan plan_joint_motion(const CollisionChecker& checker, const ArmModel& robot, const Joints& start,
                            const Joints& goal, double check_step_rad, double range_rad, std::int64_t check_budget, double time_s,
                            std::uint64_t seed);

}  // namespace coverpath::detail
