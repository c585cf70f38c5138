#pragma once
//! \file viewpoints.h
//! Nozzle poses for the clusters (paper §II-B/C): the tip at r_s along the
//! proxy normal, aimed at the generator, with the straight ray checked for
//! self-occlusion and, where it is blocked, the nearest clear candidate ray.

#include "coverpath/core/nozzle.h"
#include "coverpath/segment/ccvt.h"
#include "coverpath/view/candidate_rays.h"
#include "coverpath/view/ray_caster.h"

#include <Eigen/Geometry>

#include <functional>
#include <span>
#include <vector>

namespace coverpath {

struct ViewOptions {
  double standoff_m = Nozzle::kDefaultStandoff;                             //!< r_s (m)
  double nozzle_radius_m = Nozzle::kDefaultRadius;  //!< r_c (m)
  double cap_angle_rad = 1.0471975511965976;           //!< φ of the candidate set
  //! The ray starts this far off the surface, relative to the bounding-box
  //! diagonal, so it does not hit its own face.
  double surface_offset_rel = 1e-6;
  //! Compute each viewpoint's jet visibility (one ray per face).
  bool jet_visibility = true;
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

//! The rays check_view tries, in its order (the original, then the
//! candidate set aligned with it), that lie within `max_angle_rad` of the
//! original and are clear for `standoff_m`: each is handed to `visit` until
//! one call returns true. Returns whether one did. The robot stage walks them
//! to find the first ray the arm can use.
bool visit_clear_rays(const RayCaster& caster, const CandidateRays& candidates, const Eigen::Vector3d& point,
                      const Eigen::Vector3d& face_normal, const Eigen::Vector3d& ray, double standoff_m,
                      double offset_m, double max_angle_rad, const std::function<bool(const ViewRay&)>& visit);

//! An orthonormal frame whose third column is `z` (deterministic choice of x).
Eigen::Matrix3d frame_with_z(const Eigen::Vector3d& z);

struct Viewpoint {
  std::int32_t cluster = 0;
  std::int32_t face = -1;  //!< the face z_i lies on
  Eigen::Vector3d surface_point = Eigen::Vector3d::Zero();  //!< z_i (m)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();        //!< proxy normal n_i
  Eigen::Vector3d position = Eigen::Vector3d::Zero();       //!< nozzle tip, z_i + r_s·ray (m)
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();    //!< jet direction, tip to z_i (unit)
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  //!< tool frame, its z along `direction`
  ViewStatus status = ViewStatus::kClear;
  std::int32_t candidate = 0;
  double ray_angle_rad = 0.0;  //!< between the used ray and the proxy normal
  //! Share of the cluster's area the nozzle tip sees: faces turned towards
  //! the tip whose centroid has a clear line to it (area-weighted, in [0, 1]).
  double jet_visibility = 0.0;
};

struct ViewResult {
  std::vector<Viewpoint> viewpoints;  //!< one per cluster, by cluster id
  CandidateRays candidates;
  std::int64_t clear = 0, corrected = 0, occluded = 0;
  //! Per face, 1 when its own cluster's nozzle tip sees it (jet visibility);
  //! empty when jet visibility was not computed.
  std::vector<std::uint8_t> face_seen;
  double jet_visibility_mean = 0.0;  //!< area-weighted over the whole surface
  double jet_visibility_min = 0.0;   //!< the worst viewpoint
  std::int64_t rays_cast = 0;        //!< occlusion and visibility rays together
  double seconds_candidates = 0.0, seconds_bvh = 0.0, seconds_occlusion = 0.0, seconds_visibility = 0.0;
  double seconds = 0.0;              //!< the whole stage
};

//! Jet visibility of every face from the tip of its own cluster's viewpoint:
//! per face 1 when the face is turned towards the tip and the segment from its
//! centroid (offset by `offset_m` along its normal) to the tip is clear.
std::vector<std::uint8_t> faces_seen(const TriMesh& mesh, const RayCaster& caster,
                                     std::span<const std::int32_t> face_cluster,
                                     std::span<const Viewpoint> viewpoints, double offset_m);

//! Throws OptionError naming the first bad option (cheap; call before any work).
void check_view_options(const ViewOptions& options);

//! One viewpoint per cluster. Parallel; deterministic.
ViewResult plan_viewpoints(const TriMesh& mesh, const Segmentation& seg, const ViewOptions& options = {});

//! The candidate set plan_viewpoints uses with these options.
CandidateRays candidate_rays_for(const ViewOptions& options);

//! The same on a BVH of `mesh` built before and, when given, the candidate
//! set of an earlier run with the same options (it depends on the options
//! only): the pipeline measures a plan several times as the fill-in and the
//! tightening change it, and both cost more than the viewpoints themselves.
//! Gives the same viewpoints as the overload above.
ViewResult plan_viewpoints(const TriMesh& mesh, const Segmentation& seg, const ViewOptions& options,
                           const RayCaster& caster, const CandidateRays* candidates = nullptr);

}  // namespace coverpath
