#include "coverpath/view/viewpoints.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>

namespace coverpath {

const char* to_string(ViewStatus status) {
  switch (status) {
    case ViewStatus::kClear: return "clear";
    case ViewStatus::kCorrected: return "corrected";
    case ViewStatus::kOccluded: return "occluded";
  }
  return "?";
}

Eigen::Matrix3d frame_with_z(const Eigen::Vector3d& z) {
  const Eigen::Vector3d n = z.normalized();
  // The world axis least aligned with z gives a stable x.
  Eigen::Index least = 0;
  n.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d x = Eigen::Vector3d::Unit(least).cross(n).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = n.cross(x);
  r.col(2) = n;
  return r;
}

ViewRay check_view(const RayCaster& caster, const CandidateRays& candidates, const Eigen::Vector3d& point,
                   const Eigen::Vector3d& face_normal, const Eigen::Vector3d& ray, double standoff_m,
                   double offset_m) {
  const Eigen::Vector3d from = point + offset_m * face_normal;
  const Eigen::Vector3d original = ray.normalized();
  ViewRay out;
  out.ray = original;
  if (!caster.occluded(from, original, 0.0, standoff_m)) return out;
  // AlignCR: the candidate set rotated so that c_1 lies along the blocked ray.
  const Eigen::Matrix3d frame = frame_with_z(original);
  for (std::size_t k = 1; k < candidates.directions.size(); ++k) {
    const Eigen::Vector3d d = frame * candidates.directions[k];
    if (!caster.occluded(from, d, 0.0, standoff_m)) {
      out.status = ViewStatus::kCorrected;
      out.ray = d;
      out.candidate = static_cast<std::int32_t>(k);
      out.angle_rad = std::acos(std::clamp(d.dot(original), -1.0, 1.0));
      return out;
    }
  }
  out.status = ViewStatus::kOccluded;
  return out;
}

ViewResult plan_viewpoints(const TriMesh& mesh, const Segmentation& seg, const ViewOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  ViewResult result;
  result.candidates = candidate_rays(
      {.standoff_m = options.standoff_m, .nozzle_radius_m = options.nozzle_radius_m, .cap_angle_rad = options.cap_angle_rad});
  const RayCaster caster(mesh);
  const double offset = options.surface_offset_rel * mesh.diagonal();
  result.viewpoints.resize(seg.clusters.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, seg.clusters.size(), 16), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Cluster& c = seg.clusters[i];
      Viewpoint& v = result.viewpoints[i];
      v.cluster = c.id;
      v.surface_point = c.generator;
      v.normal = c.normal;
      Eigen::Vector3d face_normal = mesh.normal(c.generator_face);
      if (face_normal.squaredNorm() == 0.0) face_normal = c.normal;
      const ViewRay r = check_view(caster, result.candidates, c.generator, face_normal, c.normal, options.standoff_m, offset);
      v.status = r.status;
      v.candidate = r.candidate;
      v.ray_angle_rad = r.angle_rad;
      v.position = c.generator + options.standoff_m * r.ray;
      v.direction = -r.ray;
      v.orientation = Eigen::Quaterniond(frame_with_z(v.direction)).normalized();
    }
  });
  for (const Viewpoint& v : result.viewpoints) {
    result.clear += v.status == ViewStatus::kClear;
    result.corrected += v.status == ViewStatus::kCorrected;
    result.occluded += v.status == ViewStatus::kOccluded;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace coverpath
