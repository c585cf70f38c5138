#pragma once
//! \file delivered_coverage.h
//! What a nozzle shot really cleans. A face is blown by a shot when (1) its
//! centroid lies within geodesic distance r_c of the shot's aim point (the
//! cluster's generator, measured as the coverage figure is), (2) its normal
//! lies within θ0 of the reversed jet direction, and (3) the segment from the
//! nozzle tip to the face is clear of the part. Counted over every planned
//! viewpoint this is the *planned* coverage; over the viewpoints the robot's
//! trajectory executes, with the rays it uses, the *delivered* coverage.

#include "coverpath/core/nozzle.h"
#include "coverpath/metrics/coverage.h"
#include "coverpath/view/ray_caster.h"

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <vector>

namespace coverpath {

//! One nozzle shot, in the part's frame.
struct Shot {
  std::int32_t cluster = 0;  //!< whose generator it aims at (its patch distances give condition 1)
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();         //!< nozzle tip (m)
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();  //!< jet direction, unit, tip towards the surface
};

struct DeliveryOptions {
  double radius_m = Nozzle::kDefaultRadius;   //!< r_c
  double max_angle_rad = Nozzle::kDefaultMaxAngle;      //!< θ0 between a face's normal and the reversed jet
  //! The segment starts this far off the face along its normal, so it does
  //! not hit the face itself (m).
  double offset_m = 1e-7;
};

//! Per face, how many shots blow it. `patch_faces[c]` and `patch_distances[c]`
//! list the faces around generator c and their geodesic distances (as
//! ClusterGeodesics keeps them; negative: farther than r_c). Parallel over
//! shots, deterministic. Throws Error (kInternal) for a shot whose cluster has
//! no patch.
std::vector<std::int32_t> delivered_counts(const TriMesh& mesh, const RayCaster& caster,
                                           std::span<const std::vector<std::int32_t>> patch_faces,
                                           std::span<const std::vector<float>> patch_distances,
                                           std::span<const Shot> shots, const DeliveryOptions& options = {});

//! Per shot, the faces it blows (in its patch's order), as delivered_counts
//! counts them.
std::vector<std::vector<std::int32_t>> delivered_faces(const TriMesh& mesh, const RayCaster& caster,
                                                       std::span<const std::vector<std::int32_t>> patch_faces,
                                                       std::span<const std::vector<float>> patch_distances,
                                                       std::span<const Shot> shots,
                                                       const DeliveryOptions& options = {});

//! `count` unit directions spread evenly over the cap within `max_angle_rad`
//! of +z (a Fibonacci spiral by area), the pole first and then by their
//! angle from it. Deterministic.
std::vector<Eigen::Vector3d> cap_directions(double max_angle_rad, std::int32_t count);

//! The directions the unblowable test samples by default: 256 over the
//! θ0 cap, about 6° apart at θ0 = 60°. The view stage's candidate rays are
//! too few for it (at r_s = 5 cm and r_c = 5√2 mm, 46 of them, 16° apart):
//! sampled with those, a face that only a narrow opening lets a jet reach
//! was called unblowable.
constexpr std::int32_t kUnblowableDirections = 256;

//! A jet that reaches a face: its direction (unit, world frame, from the
//! face out; zero: none does) and the standoff it is clear for.
struct ClearJet {
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  double standoff_m = 0.0;
};

//! Per face, 1 when no nozzle pose can blow it: at every standoff of
//! `standoffs_m` (longest first, as Nozzle::standoffs), every direction of
//! `directions` (unit, in a frame whose +z is the face normal) that lies
//! within `max_angle_rad` of the normal is blocked by the part within that
//! standoff of the face's centroid (offset by `offset_m` along its normal),
//! as at the bottom of a deep slot. Sampled: a face is called blowable as
//! soon as one sampled direction is clear, longest standoff first and then
//! in the given order. With `clear_jets`, per face that first clear jet too
//! (zero where none is, or the face has no area). Parallel, deterministic.
std::vector<std::uint8_t> unblowable_faces(const TriMesh& mesh, const RayCaster& caster,
                                           std::span<const Eigen::Vector3d> directions,
                                           const std::vector<double>& standoffs_m, double max_angle_rad,
                                           double offset_m, std::vector<ClearJet>* clear_jets = nullptr);

}  // namespace coverpath
