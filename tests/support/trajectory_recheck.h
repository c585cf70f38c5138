#pragma once
//! \file trajectory_recheck.h
//! An independent re-check of a written plan (issue 20): a second collision
//! model that shares no code with CollisionChecker, the library's forward
//! kinematics, RayCaster or the trajectory timing. It reads the plan's own
//! files (trajectory.json, viewpoints.json, toolpath.yaml) and takes only the
//! cell's *data* (DH numbers, capsules, tool, obstacles, limits) from the
//! library.
//!
//! The model: every link capsule and the nozzle cylinder, without the
//! planner's collision margin; the part placed by the documented rule, its
//! boundary loops capped so an open scan counts as the solid it came from;
//! obstacles and the holder analytically. Distances are exact or certified
//! lower bounds: segment to triangle through an Embree point query over a BVH
//! built here, segment to box and cylinder by minimising a convex function,
//! segment to segment for self-collision, and the nozzle's flat-ended
//! cylinder by separating planes. Along the trajectory, conservative
//! advancement over a 1 ms grid proves a positive clearance for the
//! continuous motion, not only at the samples (docs/robot.md).

#include "coverpath/robot/cell.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace coverpath::test {

// ---- distances, written for this model ------------------------------------

//! The point of triangle abc closest to p (Ericson, Real-Time Collision
//! Detection §5.1.5).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c);
//! Distance between segments p0p1 and q0q1 (either may be a point).
double segment_segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                                const Eigen::Vector3d& q1);
//! Distance between segment p0p1 and the (filled) triangle abc; 0 when they meet.
double segment_triangle_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& b, const Eigen::Vector3d& c);
//! A lower bound, within 1e-10 · |p0p1| of the exact value, on the distance
//! between segment p0p1 and a solid box (edge lengths `size`, centred at
//! `pose`) or a solid cylinder (axis along the pose's z).
double segment_box_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Isometry3d& pose,
                            const Eigen::Vector3d& size);
double segment_cylinder_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Isometry3d& pose,
                                 double radius, double length);

//! A solid cylinder: centre, unit axis, half its length, radius.
struct SolidCylinder {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero(), axis = Eigen::Vector3d::UnitZ();
  double half_length = 0.0, radius = 0.0;
};
//! Lower bounds on the distance between a solid cylinder and a (filled)
//! triangle, a solid box, a capsule or another solid cylinder; ≤ 0 when they
//! meet. Each takes the best of a cheap bound and alternating projections
//! between the two convex sets, where every step's separating plane bounds
//! the distance from below; converged, within 1e-10 m of the exact value.
double cylinder_triangle_distance(const SolidCylinder& cylinder, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c);
double cylinder_box_distance(const SolidCylinder& cylinder, const Eigen::Isometry3d& pose, const Eigen::Vector3d& size);
double cylinder_capsule_distance(const SolidCylinder& cylinder, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                 double radius);
double cylinder_cylinder_distance(const SolidCylinder& a, const SolidCylinder& b);

// ---- the plan's files --------------------------------------------------------

//! trajectory.json as written (docs/artifacts.md).
struct TrajectoryFile {
  struct Dwell {
    std::int32_t cluster = -1;
    double start_s = 0.0, duration_s = 0.0;
  };
  std::string robot;
  double duration_s = 0.0;
  std::vector<double> times;
  std::vector<Joints> positions, velocities, accelerations;
  std::vector<Dwell> dwells;
};
//! Throws std::runtime_error naming the file and key when a key is missing or
//! a point does not hold six numbers per field.
TrajectoryFile read_trajectory_json(const std::filesystem::path& path);

//! One `{cluster, pose}` of toolpath.yaml: the TCP in the robot base frame.
struct ToolpathPose {
  std::int32_t cluster = -1;
  Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
};
std::vector<ToolpathPose> read_toolpath_yaml(const std::filesystem::path& path);

//! The joint motion the points describe. Between two points the acceleration
//! is constant (points at every profile corner, docs/robot.md), so the
//! interval's acceleration follows from the two velocities and the position
//! inside is q_i + v_i τ + ½ a_i τ², exact. The constructor measures how far
//! the published numbers are from that model.
class PiecewiseMotion {
 public:
  explicit PiecewiseMotion(const TrajectoryFile& file);

  double start_s() const { return times_.front(); }
  double end_s() const { return times_.back(); }
  Joints position(double t) const;
  //! ∫|q̇_j| dt from the start to t, per joint (the path length a point's
  //! bound needs: it counts a reversal inside an interval both ways).
  Joints travel(double t) const;

  //! Largest |q_{i+1} − (q_i + v_i Δt + ½ a_i Δt²)| over intervals and joints (rad).
  double worst_position_gap_rad() const { return worst_position_gap_rad_; }
  //! Largest distance of a published acceleration from the span of its two
  //! intervals' accelerations (equal to both inside a phase, anywhere between
  //! them at a corner where it jumps), rad/s².
  double worst_acceleration_gap() const { return worst_acceleration_gap_; }
  //! Largest |a_i| / limit and |v| / limit (pass the limits times the speed
  //! scale), and the position limits' worst excess (rad, ≤ 0 when inside),
  //! the extremes inside intervals included.
  double worst_acceleration_ratio(const Joints& max_acceleration) const;
  double worst_velocity_ratio(const Joints& max_velocity) const;
  double worst_limit_excess_rad(const Joints& lower, const Joints& upper) const;

 private:
  std::size_t interval(double t) const;
  std::vector<double> times_;
  std::vector<Joints> q_, v_, a_;  // a_[i]: interval i's acceleration
  std::vector<Joints> travel_;     // travel() at each point
  double worst_position_gap_rad_ = 0.0, worst_acceleration_gap_ = 0.0;
};

// ---- the model ---------------------------------------------------------------

//! One moving (or fixed) body: a segment in a DH frame swept by a radius, a
//! capsule, or with `flat_ends` the solid cylinder on it (the nozzle).
struct RecheckBody {
  std::string name;
  int frame = 0;
  int link = -1;  //!< a URDF arm's link (0 the base); -1 for a UR's capsules
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0.0;
  bool flat_ends = false;
};

//! The clearance at one configuration: the smallest gap between a body and
//! the part, an obstacle, or a body at least three links away (≤ 0 when they
//! touch or overlap), and which pair it is.
struct Clearance {
  double environment_m = 0.0;  //!< body to part or obstacle
  double self_m = 0.0;         //!< body to body
  std::string body, other;     //!< the pair of the smaller of the two
  double value_m() const { return std::min(environment_m, self_m); }
};

struct RecheckOptions {
  double sample_step_s = 1e-3;    //!< the grid every sample of which is covered
  double advance_fraction = 0.8;  //!< skip ahead while the motion bound is below this share of the clearance
  double chunk_s = 2.0;           //!< parallel work unit
  double until_s = std::numeric_limits<double>::infinity();  //!< check [start, until_s] (slow builds)
};

struct RecheckResult {
  //! The smallest clearance over every 1 ms sample (each one evaluated, or
  //! proven above it by the motion bound).
  double min_clearance_m = 0.0;
  double min_at_s = 0.0;
  std::string min_body, min_other;
  //! A lower bound on the clearance over the continuous motion (every
  //! instant, not only the samples); > 0 proves it collision-free.
  double certified_min_m = 0.0;
  std::int64_t evaluations = 0;           //!< configurations whose clearance was computed
  std::int64_t refining_evaluations = 0;  //!< of which to pin the minimum down to its sample
  std::int64_t samples = 0;               //!< 1 ms samples covered
  std::int64_t colliding_evaluations = 0;
  double first_collision_s = -1.0;
  std::string first_collision;  //!< "body / other"
  double seconds = 0.0;
};

//! The independent model of a cell with its part. Thread-safe after
//! construction.
class TrajectoryRecheck {
 public:
  //! `part` in the part's frame (metres). Uses the cell's data only: DH
  //! numbers or the URDF chain's joints, link capsules and allowed contacts,
  //! tool, obstacles, part placement and holder.
  TrajectoryRecheck(const Cell& cell, const TriMesh& part);
  ~TrajectoryRecheck();
  TrajectoryRecheck(const TrajectoryRecheck&) = delete;
  TrajectoryRecheck& operator=(const TrajectoryRecheck&) = delete;

  //! Part frame → base frame by docs/robot.md: rotate by part.rpy (fixed x, y,
  //! z), then put the bounding-box bottom centre of the rotated part at
  //! part.position.
  const Eigen::Isometry3d& part_pose() const;
  std::int32_t capped_holes() const;  //!< boundary loops closed by a fan
  //! Per joint j, a bound on the distance from joint j's axis of any body
  //! point it moves, in every configuration: no point moves farther than
  //! Σ_j R_j ∫|q̇_j| dt.
  const Joints& reach_bound_m() const;
  const std::vector<RecheckBody>& bodies() const;

  //! Frames 0..n: a UR's by the DH product Rz(q) Tz(d) Tx(a) Rx(alpha), a
  //! URDF arm's by its joints' origins and axes, multiplied out here.
  ArmFrames frames(const Joints& q) const;
  //! The nozzle tip (the TCP), flange · (0, 0, tool length).
  Eigen::Isometry3d tcp(const Joints& q) const;
  Clearance clearance(const Joints& q) const;
  //! Every body's axis midpoint lies outside the (capped) part by the parity
  //! of ray crossings, agreed by three directions. Throws std::runtime_error
  //! when the directions disagree.
  bool outside_part(const Joints& q) const;

  //! The clearance along the motion: from each evaluation, ahead to the
  //! farthest grid sample the motion bound keeps clear by
  //! `advance_fraction` of it; between evaluations (c_a + c_b − δ)/2 bounds
  //! the clearance (self pairs close in from both sides: 2δ), bisected where
  //! it is not positive. Parallel over chunks of `chunk_s`.
  RecheckResult run(const PiecewiseMotion& motion, const RecheckOptions& options = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coverpath::test
