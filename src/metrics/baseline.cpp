#include "coverpath/metrics/baseline.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/geodesic/exact_geodesic.h"
#include "../segment/detail/point_index.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <queue>
#include <random>

namespace coverpath {

Baseline random_viewpoint_baseline(const TriMesh& mesh, const BaselineOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.viewpoints <= 0 || !(options.radius_m > 0) || options.candidates_per_viewpoint <= 0) {
    throw OptionError("baseline: the viewpoint count, the radius and the candidates per viewpoint must be positive");
  }
  Baseline out;
  // Candidates uniform by area: a face by its area, a point uniform in it.
  const std::int64_t n = static_cast<std::int64_t>(options.viewpoints) * options.candidates_per_viewpoint;
  std::vector<double> cdf(static_cast<std::size_t>(mesh.num_faces()));
  double total = 0.0;
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) cdf[f] = total += mesh.face_areas()(f);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<SurfacePoint> candidates(static_cast<std::size_t>(n));
  for (auto& c : candidates) {
    const double x = u(rng) * total;
    c.face = static_cast<std::int32_t>(std::min<std::ptrdiff_t>(
        std::upper_bound(cdf.begin(), cdf.end(), x) - cdf.begin(), mesh.num_faces() - 1));
    const double s = std::sqrt(u(rng)), t = u(rng);
    c.barycentric = Eigen::Vector3d(1.0 - s, s * (1.0 - t), s * t);
  }
  std::vector<std::vector<std::int32_t>> covers(candidates.size());
  tbb::parallel_for(std::size_t{0}, candidates.size(),
                    [&](std::size_t i) { covers[i] = faces_within(mesh, candidates[i], options.radius_m); });

  // Greedy set cover by uncovered area, lazily re-evaluated (gains only shrink).
  std::vector<std::uint8_t> covered(static_cast<std::size_t>(mesh.num_faces()), 0);
  auto gain = [&](std::size_t i) {
    double g = 0.0;
    for (const std::int32_t f : covers[i]) g += covered[f] ? 0.0 : mesh.face_areas()(f);
    return g;
  };
  using Entry = std::pair<double, std::int64_t>;  // (gain, -index): ties to the lower index
  std::priority_queue<Entry> queue;
  for (std::size_t i = 0; i < candidates.size(); ++i) queue.emplace(gain(i), -static_cast<std::int64_t>(i));
  out.counts.assign(static_cast<std::size_t>(mesh.num_faces()), 0);
  while (static_cast<std::int32_t>(out.viewpoints.size()) < options.viewpoints && !queue.empty()) {
    const auto [g, neg] = queue.top();
    queue.pop();
    const auto i = static_cast<std::size_t>(-neg);
    const double now = gain(i);
    if (now < g && !queue.empty() && now < queue.top().first) {
      queue.emplace(now, neg);  // stale: put back with its true gain
      continue;
    }
    out.viewpoints.push_back(candidates[i]);
    for (const std::int32_t f : covers[i]) {
      covered[f] = 1;
      ++out.counts[f];
    }
  }
  out.candidates = n;
  out.coverage = coverage_metrics(mesh, out.counts, static_cast<std::int64_t>(out.viewpoints.size()));
  // Clusters by nearest viewpoint, so RSD and F_unreach can be compared.
  std::vector<Eigen::Vector3d> points;
  std::vector<Cluster> clusters(out.viewpoints.size());
  for (std::size_t k = 0; k < out.viewpoints.size(); ++k) {
    points.push_back(position(mesh, out.viewpoints[k]));
    clusters[k].id = static_cast<std::int32_t>(k);
    clusters[k].normal = mesh.normal(out.viewpoints[k].face);
  }
  if (!points.empty()) {
    const detail::PointIndex index(points);
    std::vector<std::int32_t> label(static_cast<std::size_t>(mesh.num_faces()));
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
      label[f] = index.nearest(mesh.centroid(f));
      clusters[label[f]].area_m2 += mesh.face_areas()(f);
      ++clusters[label[f]].num_faces;
    }
    out.clusters = segmentation_metrics(mesh, label, clusters, Nozzle{.radius_m = options.radius_m}.footprint_m2(),
                                         Nozzle::kDefaultMaxAngle);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace coverpath
