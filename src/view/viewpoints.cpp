#include "coverpath/view/viewpoints.h"

#include "coverpath/core/exceptions.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>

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

bool visit_clear_rays(const RayCaster& caster, const CandidateRays& candidates, const Eigen::Vector3d& point,
                      const Eigen::Vector3d& face_normal, const Eigen::Vector3d& ray, double standoff_m,
                      double offset_m, double max_angle_rad, const std::function<bool(const ViewRay&)>& visit) {
  const Eigen::Vector3d from = point + offset_m * face_normal;
  const Eigen::Vector3d original = ray.normalized();
  ViewRay out;
  out.ray = original;
  if (!caster.occluded(from, original, 0.0, standoff_m) && visit(out)) return true;
  // AlignCR: the candidate set rotated so that c_1 lies along the original ray.
  const Eigen::Matrix3d frame = frame_with_z(ray);
  for (std::size_t k = 1; k < candidates.directions.size(); ++k) {
    const Eigen::Vector3d d = frame * candidates.directions[k];
    const double angle = std::acos(std::clamp(d.dot(original), -1.0, 1.0));
    if (angle > max_angle_rad + 1e-12 || caster.occluded(from, d, 0.0, standoff_m)) continue;
    out.status = ViewStatus::kCorrected;
    out.ray = d;
    out.candidate = static_cast<std::int32_t>(k);
    out.angle_rad = angle;
    if (visit(out)) return true;
  }
  return false;
}

ViewRay check_view(const RayCaster& caster, const CandidateRays& candidates, const Eigen::Vector3d& point,
                   const Eigen::Vector3d& face_normal, const Eigen::Vector3d& ray, double standoff_m,
                   double offset_m) {
  ViewRay first;
  const bool clear = visit_clear_rays(caster, candidates, point, face_normal, ray, standoff_m, offset_m, M_PI,
                                      [&](const ViewRay& r) {
                                        first = r;
                                        return true;
                                      });
  if (!clear) {
    first = ViewRay{};
    first.ray = ray.normalized();
    first.status = ViewStatus::kOccluded;
  }
  return first;
}

void check_view_options(const ViewOptions& o) {
  if (!(o.standoff_m > 0) || !std::isfinite(o.standoff_m)) throw OptionError("--standoff must be a positive length in metres");
  if (!(o.nozzle_radius_m > 0) || !std::isfinite(o.nozzle_radius_m)) throw OptionError("the nozzle radius must be positive");
  if (!(o.cap_angle_rad > 0) || !(o.cap_angle_rad < M_PI / 2)) {
    throw OptionError("--cap-angle must lie in (0, pi/2) rad, not " + std::to_string(o.cap_angle_rad));
  }
  if (!(o.surface_offset_rel >= 0) || !(o.surface_offset_rel < 1e-2)) {
    throw OptionError("the surface offset must lie in [0, 0.01) of the diagonal");
  }
}

std::vector<std::uint8_t> faces_seen(const TriMesh& mesh, const RayCaster& caster,
                                     std::span<const std::int32_t> face_cluster,
                                     std::span<const Viewpoint> viewpoints, double offset_m) {
  const std::int32_t nf = mesh.num_faces();
  std::vector<std::uint8_t> facing(static_cast<std::size_t>(nf), 0);
  std::vector<Segment> segments(static_cast<std::size_t>(nf));
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, nf, 4096), [&](const auto& range) {
    for (std::int32_t f = range.begin(); f != range.end(); ++f) {
      const Eigen::Vector3d& tip = viewpoints[static_cast<std::size_t>(face_cluster[f])].position;
      const Eigen::Vector3d n = mesh.normal(f);
      const Eigen::Vector3d from = mesh.centroid(f) + offset_m * n;
      facing[f] = n.dot(tip - from) > 0.0 ? 1 : 0;
      segments[f] = {from, facing[f] ? tip : from};
    }
  });
  std::vector<std::uint8_t> blocked = caster.occluded(segments);
  for (std::int32_t f = 0; f < nf; ++f) facing[f] = facing[f] && !blocked[f];
  return facing;
}

CandidateRays candidate_rays_for(const ViewOptions& options) {
  return candidate_rays({.standoff_m = options.standoff_m,
                         .nozzle_radius_m = options.nozzle_radius_m,
                         .cap_angle_rad = options.cap_angle_rad});
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The viewpoints and jet visibility, on result.candidates and `caster`.
void place_viewpoints(const TriMesh& mesh, const Segmentation& seg, const ViewOptions& options,
                      const RayCaster& caster, ViewResult& result) {
  auto t = Clock::now();
  const double offset = options.surface_offset_rel * mesh.diagonal();
  result.viewpoints.resize(seg.clusters.size());
  std::vector<std::int32_t> rays(seg.clusters.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, seg.clusters.size(), 16), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Cluster& c = seg.clusters[i];
      Viewpoint& v = result.viewpoints[i];
      v.cluster = c.id;
      v.face = c.generator_face;
      v.surface_point = c.generator;
      v.normal = c.normal;
      Eigen::Vector3d face_normal = mesh.normal(c.generator_face);
      if (face_normal.squaredNorm() == 0.0) face_normal = c.normal;
      // A fill-in shot may come closer than r_s (Cluster::standoff_m).
      const double standoff = c.standoff_m > 0.0 ? c.standoff_m : options.standoff_m;
      const ViewRay r = check_view(caster, result.candidates, c.generator, face_normal, c.normal, standoff, offset);
      v.status = r.status;
      v.candidate = r.candidate;
      v.ray_angle_rad = r.angle_rad;
      v.position = c.generator + standoff * r.ray;
      v.direction = -r.ray;
      v.orientation = Eigen::Quaterniond(frame_with_z(v.direction)).normalized();
      rays[i] = r.status == ViewStatus::kOccluded ? static_cast<std::int32_t>(result.candidates.directions.size())
                                                  : r.candidate + 1;
    }
  });
  for (const Viewpoint& v : result.viewpoints) {
    result.clear += v.status == ViewStatus::kClear;
    result.corrected += v.status == ViewStatus::kCorrected;
    result.occluded += v.status == ViewStatus::kOccluded;
  }
  for (const auto r : rays) result.rays_cast += r;
  result.seconds_occlusion = since(t);
  if (options.jet_visibility && !result.viewpoints.empty()) {
    t = Clock::now();
    result.face_seen = faces_seen(mesh, caster, seg.face_cluster, result.viewpoints, offset);
    result.rays_cast += mesh.num_faces();
    std::vector<double> seen(seg.clusters.size(), 0.0), area(seg.clusters.size(), 0.0);
    double seen_total = 0.0;
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
      const auto c = static_cast<std::size_t>(seg.face_cluster[f]);
      area[c] += mesh.face_areas()(f);
      if (result.face_seen[f]) {
        seen[c] += mesh.face_areas()(f);
        seen_total += mesh.face_areas()(f);
      }
    }
    result.jet_visibility_min = 1.0;
    for (std::size_t i = 0; i < seg.clusters.size(); ++i) {
      result.viewpoints[i].jet_visibility = area[i] > 0.0 ? seen[i] / area[i] : 0.0;
      result.jet_visibility_min = std::min(result.jet_visibility_min, result.viewpoints[i].jet_visibility);
    }
    result.jet_visibility_mean = mesh.total_area() > 0.0 ? seen_total / mesh.total_area() : 0.0;
    result.seconds_visibility = since(t);
  }
}

}  // namespace

ViewResult plan_viewpoints(const TriMesh& mesh, const Segmentation& seg, const ViewOptions& options) {
  const auto start = Clock::now();
  check_view_options(options);
  ViewResult result;
  // The candidate set and the BVH do not depend on each other: build both at once.
  std::optional<RayCaster> built;
  tbb::parallel_invoke(
      [&] {
        const auto t = Clock::now();
        result.candidates = candidate_rays_for(options);
        result.seconds_candidates = since(t);
      },
      [&] {
        const auto t = Clock::now();
        built.emplace(mesh);
        result.seconds_bvh = since(t);
      });
  place_viewpoints(mesh, seg, options, *built, result);
  result.seconds = since(start);
  return result;
}

ViewResult plan_viewpoints(const TriMesh& mesh, const Segmentation& seg, const ViewOptions& options,
                           const RayCaster& caster, const CandidateRays* candidates) {
  const auto start = Clock::now();
  check_view_options(options);
  ViewResult result;
  if (candidates != nullptr) {
    result.candidates = *candidates;
  } else {
    result.candidates = candidate_rays_for(options);
    result.seconds_candidates = since(start);
  }
  place_viewpoints(mesh, seg, options, caster, result);
  result.seconds = since(start);
  return result;
}

}  // namespace coverpath
