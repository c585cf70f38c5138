#pragma once
//! \file viewpoints.h
//! Nozzle poses for the clusters (paper §II-B/C): the tip at r_s along the
//! proxy normal, aimed at the generator, with the straight ray checked for
//! self-occlusion and, where it is blocked, the nearest clear candidate ray.

#include "coverpath/segment/ccvt.h"
#include "coverpath/view/candidate_rays.h"
#include "coverpath/view/ray_caster.h"

#include <Eigen/Geometry>

#include <vector>

namespace coverpath {

struct ViewOptions {
  double standoff_m = 0.05;                             //!< r_s (m)
  double nozzle_radius_m = 0.005 * 1.4142135623730951;  //!< r_c (m)
  double cap_angle_rad = 1.0471975511965976;           //!< φ of the candidate set
  //! The ray starts this far off the surface, relative to the bounding-box
  //! diagonal, so it does not hit its own face.
  double surface_offset_rel = 1e-6;
};

enum class ViewStatus { kClear, kCorrected, kOccluded };
const char* to_string(ViewStatus status);

//! The verdict on one ray.
struct ViewRay {
  ViewStatus status = ViewStatus::kClear;
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();  //!< unit, from the surface out to the nozzle
  std::int32_t candidate = 0;                      //!< index in the candidate set (0: the original ray)
  double angle_rad = 0.0;                          //!< between the used ray and the original one
};

//! Tests the ray from `point` along `ray` (length r_s) and, if it is blocked,
//! the candidate set rotated so that c_1 lies along it (AlignCR), in order;
//! the first clear one wins. `face_normal` offsets the start off the surface.
ViewRay check_view(const RayCaster& caster, const CandidateRays& candidates, const Eigen::Vector3d& point,
                   const Eigen::Vector3d& face_normal, const Eigen::Vector3d& ray, double standoff_m,
                   double offset_m);

//! An orthonormal frame whose third column is `z` (deterministic choice of x).
Eigen::Matrix3d frame_with_z(const Eigen::Vector3d& z);

struct Viewpoint {
  std::int32_t cluster = 0;
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();  //!< z_i (m)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();        //!< proxy normal n_i
  Eigen::Vector3d position = Eigen::Vector3d::Zero();       //!< nozzle tip, z_i + r_s·ray (m)
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();    //!< jet direction, tip to z_i (unit)
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  //!< tool frame, its z along `direction`
  ViewStatus status = ViewStatus::kClear;
  std::int32_t candidate = 0;
  double ray_angle_rad = 0.0;  //!< between the used ray and the proxy normal
};

struct ViewResult {
  std::vector<Viewpoint> viewpoints;  //!< one per cluster, by cluster id
  CandidateRays candidates;
  std::int64_t clear = 0, corrected = 0, occluded = 0;
  double seconds = 0.0;
};

//! One viewpoint per cluster. Parallel; deterministic.
ViewResult plan_viewpoints(const TriMesh& mesh, const Segmentation& seg, const ViewOptions& options = {});

}  // namespace coverpath
