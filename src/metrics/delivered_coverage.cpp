#include "coverpath/metrics/delivered_coverage.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/view/viewpoints.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <string>

namespace coverpath {

std::vector<std::vector<std::int32_t>> delivered_faces(const TriMesh& mesh, const RayCaster& caster,
                                                       std::span<const std::vector<std::int32_t>> patch_faces,
                                                       std::span<const std::vector<float>> patch_distances,
                                                       std::span<const Shot> shots, const DeliveryOptions& options) {
  const double cos_max = std::cos(options.max_angle_rad);
  // Per shot, the faces that pass the distance and angle tests, and the
  // segments whose clearance decides the rest; all segments go to Embree in
  // one stream.
  for (std::size_t s = 0; s < shots.size(); ++s) {
    const auto c = static_cast<std::size_t>(shots[s].cluster);
    if (shots[s].cluster < 0 || c >= patch_faces.size() || c >= patch_distances.size() ||
        patch_faces[c].size() != patch_distances[c].size()) {
      throw Error(ErrorKind::kInternal, "delivered coverage: shot " + std::to_string(s) + " aims at cluster " +
                                            std::to_string(shots[s].cluster) + ", which has no patch distances");
    }
  }
  std::vector<std::vector<std::int32_t>> candidates(shots.size());
  std::vector<std::vector<Segment>> segments(shots.size());
  tbb::parallel_for(std::size_t{0}, shots.size(), [&](std::size_t s) {
    const Shot& shot = shots[s];
    const auto c = static_cast<std::size_t>(shot.cluster);
    for (std::size_t k = 0; k < patch_faces[c].size(); ++k) {
      const float d = patch_distances[c][k];
      if (!(d >= 0.0f && d <= options.radius_m)) continue;
      const std::int32_t f = patch_faces[c][k];
      const Eigen::Vector3d n = mesh.normal(f);
      if (-n.dot(shot.direction) < cos_max) continue;
      candidates[s].push_back(f);
      segments[s].push_back({mesh.centroid(f) + options.offset_m * n, shot.tip});
    }
  });
  std::vector<Segment> all;
  for (const auto& list : segments) all.insert(all.end(), list.begin(), list.end());
  const std::vector<std::uint8_t> blocked = caster.occluded(all);
  std::size_t at = 0;
  for (auto& faces : candidates) {
    std::size_t kept = 0;
    for (const std::int32_t f : faces)
      if (!blocked[at++]) faces[kept++] = f;
    faces.resize(kept);
  }
  return candidates;
}

std::vector<std::int32_t> delivered_counts(const TriMesh& mesh, const RayCaster& caster,
                                           std::span<const std::vector<std::int32_t>> patch_faces,
                                           std::span<const std::vector<float>> patch_distances,
                                           std::span<const Shot> shots, const DeliveryOptions& options) {
  std::vector<std::int32_t> counts(static_cast<std::size_t>(mesh.num_faces()), 0);
  for (const auto& faces : delivered_faces(mesh, caster, patch_faces, patch_distances, shots, options)) {
    for (const std::int32_t f : faces) ++counts[static_cast<std::size_t>(f)];
  }
  return counts;
}

std::vector<Eigen::Vector3d> cap_directions(double max_angle_rad, std::int32_t count) {
  // Equal-area spiral: point k at height z_k = 1 - (1 - cos θ0)(k + ½)/n,
  // turned by the golden angle; the pole itself replaces the first.
  std::vector<Eigen::Vector3d> out;
  if (count <= 0) return out;
  const double drop = 1.0 - std::cos(max_angle_rad);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  out.push_back(Eigen::Vector3d::UnitZ());
  for (std::int32_t k = 1; k < count; ++k) {
    const double z = 1.0 - drop * (static_cast<double>(k) + 0.5) / static_cast<double>(count);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = golden * static_cast<double>(k);
    out.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  // Already by falling z, so by angle from the pole.
  return out;
}

std::vector<std::uint8_t> unblowable_faces(const TriMesh& mesh, const RayCaster& caster,
                                           std::span<const Eigen::Vector3d> directions,
                                           const std::vector<double>& standoffs_m, double max_angle_rad,
                                           double offset_m, std::vector<ClearJet>* clear_jets) {
  const double cos_max = std::cos(max_angle_rad) - 1e-12;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(mesh.num_faces()), 0);
  if (clear_jets) clear_jets->assign(static_cast<std::size_t>(mesh.num_faces()), ClearJet{});
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, mesh.num_faces(), 1024), [&](const auto& range) {
    for (std::int32_t f = range.begin(); f != range.end(); ++f) {
      const Eigen::Vector3d n = mesh.normal(f);
      if (n.squaredNorm() < 0.5) continue;  // zero area: nothing to blow, nothing to report
      const Eigen::Matrix3d frame = frame_with_z(n);
      const Eigen::Vector3d from = mesh.centroid(f) + offset_m * n;
      bool clear = false;
      for (std::size_t s = 0; s < standoffs_m.size() && !clear; ++s) {
        for (std::size_t k = 0; k < directions.size() && !clear; ++k) {
          if (directions[k].z() < cos_max) continue;
          const Eigen::Vector3d d = frame * directions[k];
          clear = !caster.occluded(from, d, 0.0, standoffs_m[s]);
          if (clear && clear_jets) (*clear_jets)[static_cast<std::size_t>(f)] = {d, standoffs_m[s]};
        }
      }
      out[static_cast<std::size_t>(f)] = clear ? 0 : 1;
    }
  });
  return out;
}

}  // namespace coverpath
