#include "coverpath/geodesic/cluster_geodesics.h"

#include "coverpath/geodesic/wavefront_geodesic.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <queue>

namespace coverpath {
namespace {

// The faces of `patch` a shortest path from z_i to an adjacent generator can
// touch. U_j, an upper bound of the patch geodesic to z_j, comes from Dijkstra
// over the patch's faces along true surface paths (z_i to its face centroid,
// centroid to centroid through the midpoint of the shared edge, centroid to
// z_j). A face no such path can reach is dropped (see below).
std::vector<std::int32_t> crop_patch(const TriMesh& mesh, const Segmentation& seg, std::int32_t i,
                                     const std::vector<std::int32_t>& patch, double exact_radius,
                                     std::vector<std::int32_t>& local) {
  const Cluster& ci = seg.clusters[i];
  const auto n = static_cast<std::int32_t>(patch.size());
  for (std::int32_t k = 0; k < n; ++k) local[patch[k]] = k;
  constexpr double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(static_cast<std::size_t>(n), inf);
  using Item = std::pair<double, std::int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  const std::int32_t s = local[ci.generator_face];
  dist[s] = (ci.generator - mesh.centroid(ci.generator_face)).norm();
  heap.emplace(dist[s], s);
  while (!heap.empty()) {
    const auto [d, k] = heap.top();
    heap.pop();
    if (d > dist[k]) continue;
    const std::int32_t f = patch[k];
    for (int c = 0; c < 3; ++c) {
      const std::int32_t e = mesh.face_edges()(f, c);
      const Eigen::Vector3d mid =
          0.5 * (mesh.vertex(mesh.edge_vertices()(e, 0)) + mesh.vertex(mesh.edge_vertices()(e, 1)));
      const double to_mid = d + (mesh.centroid(f) - mid).norm();
      for (const std::int32_t g : mesh.edge_faces().row(e)) {
        const std::int32_t kg = local[g];
        if (g == f || kg < 0) continue;
        const double nd = to_mid + (mid - mesh.centroid(g)).norm();
        if (nd < dist[kg]) {
          dist[kg] = nd;
          heap.emplace(nd, kg);
        }
      }
    }
  }
  // A path of length <= U_j from z_i to z_j stays in the ellipsoid
  // |p - z_i| + |p - z_j| <= U_j; a face matters if it meets one of these, or
  // the ball of radius r around z_i where distances must be exact.
  std::vector<std::pair<Eigen::Vector3d, double>> ellipsoids;
  bool bounded = true;
  for (const std::int32_t j : ci.neighbors) {
    const Cluster& cj = seg.clusters[j];
    const double u = dist[local[cj.generator_face]] + (mesh.centroid(cj.generator_face) - cj.generator).norm();
    bounded = bounded && std::isfinite(u);
    ellipsoids.emplace_back(cj.generator, u);
  }
  std::vector<std::int32_t> kept;
  if (!bounded) {
    kept = patch;
  } else {
    for (const std::int32_t f : patch) {
      double size = 0.0;
      for (int c = 0; c < 3; ++c) size = std::max(size, (mesh.vertex(mesh.faces()(f, c)) - mesh.centroid(f)).norm());
      const double to_source = (mesh.centroid(f) - ci.generator).norm();
      bool keep = to_source <= exact_radius + size;
      for (std::size_t k = 0; k < ellipsoids.size() && !keep; ++k) {
        keep = to_source + (mesh.centroid(f) - ellipsoids[k].first).norm() <= ellipsoids[k].second + 2.0 * size;
      }
      if (keep) kept.push_back(f);
    }
  }
  for (const std::int32_t f : patch) local[f] = -1;
  return kept;
}

}  // namespace

std::vector<std::int32_t> cluster_patch(const Segmentation& seg, std::int32_t i,
                                        const std::vector<std::vector<std::int32_t>>& faces_of_cluster) {
  std::vector<std::int32_t> patch = faces_of_cluster[i];
  for (const std::int32_t j : seg.clusters[i].neighbors) {
    patch.insert(patch.end(), faces_of_cluster[j].begin(), faces_of_cluster[j].end());
  }
  std::sort(patch.begin(), patch.end());
  return patch;
}

ClusterGeodesics cluster_geodesics(const TriMesh& mesh, const Segmentation& seg, const ClusterGeodesicsOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  std::vector<std::vector<std::int32_t>> faces_of_cluster(m);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) faces_of_cluster[seg.face_cluster[f]].push_back(f);

  ClusterGeodesics out;
  out.patch_faces.resize(m);
  out.patch_distances.resize(m);
  // Per cluster i, the runs to its neighbours (in neighbour order).
  std::vector<std::vector<std::optional<GeodesicPath>>> runs(m);
  std::vector<std::int64_t> duplicates(m, 0), sweep_bytes(m, 0), cropped(m, 0), patch_size(m, 0);
  tbb::enumerable_thread_specific<std::vector<std::int32_t>> scratch(
      [&] { return std::vector<std::int32_t>(static_cast<std::size_t>(mesh.num_faces()), -1); });
  std::atomic<std::int32_t> done{0};
  // Without patch distances to keep, only the adjacent generators matter:
  // the patches are cropped, and the sweeps stop, for those alone.
  const double exact_radius = options.keep_patch_distances ? options.exact_radius_m : 0.0;
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, m, 1), [&](const auto& range) {
    for (std::int32_t i = range.begin(); i != range.end(); ++i) {
      if (options.on_progress) options.on_progress(static_cast<double>(done++) / m);
      const Cluster& ci = seg.clusters[i];
      std::vector<std::int32_t> patch = cluster_patch(seg, i, faces_of_cluster);
      patch_size[i] = static_cast<std::int64_t>(patch.size());
      std::vector<std::int32_t> used =
          options.crop_patches ? crop_patch(mesh, seg, i, patch, exact_radius, scratch.local()) : patch;
      cropped[i] = static_cast<std::int64_t>(used.size());
      // Swept until r_c (when its distances are kept) and every adjacent generator are settled.
      std::vector<SurfacePoint> targets;
      targets.reserve(ci.neighbors.size());
      for (const std::int32_t j : ci.neighbors) targets.push_back({seg.clusters[j].generator_face, seg.clusters[j].generator_barycentric});
      auto measure = [&](auto& geo, std::int64_t left_out) {
        duplicates[i] = left_out;
        geo.set_source({ci.generator_face, ci.generator_barycentric}, exact_radius, targets);
        for (const SurfacePoint& t : targets) runs[i].push_back(geo.path(t));
        if (options.keep_patch_distances) {
          const std::vector<double> d = geo.distances_to_centroids(patch);
          out.patch_distances[i].assign(d.begin(), d.end());
          out.patch_faces[i] = std::move(patch);
        }
      };
      if (options.kernel) {
        const std::unique_ptr<GeodesicKernel> geo = options.kernel(mesh, used);
        measure(*geo, geo->faces_left_out());
      } else {
        WavefrontGeodesic geo(mesh, used);
        measure(geo, geo.num_duplicate_faces());
        sweep_bytes[i] = static_cast<std::int64_t>(geo.stats().bytes);
      }
    }
  });

  for (std::int32_t i = 0; i < m; ++i) {
    out.duplicate_faces += duplicates[i];
    out.largest_sweep_bytes = std::max(out.largest_sweep_bytes, sweep_bytes[i]);
    out.cropped_faces_total += cropped[i];
    out.patch_faces_total += patch_size[i];
    const auto& nbrs = seg.clusters[i].neighbors;
    for (std::size_t k = 0; k < nbrs.size(); ++k) {
      const std::int32_t j = nbrs[k];
      if (j < i) continue;
      // The same pair from j's patch.
      const auto& back = seg.clusters[j].neighbors;
      const auto pos = std::lower_bound(back.begin(), back.end(), i) - back.begin();
      const std::optional<GeodesicPath>& from_i = runs[i][k];
      const std::optional<GeodesicPath>& from_j = runs[j][static_cast<std::size_t>(pos)];
      if (!from_i && !from_j) {
        ++out.unreachable_pairs;
        continue;
      }
      AdjacentPair pair{i, j, 0.0, {}};
      if (from_i && (!from_j || from_i->length <= from_j->length)) {
        pair.path = *from_i;
      } else {
        pair.path = *from_j;
        std::reverse(pair.path.points.begin(), pair.path.points.end());
        std::reverse(pair.path.faces.begin(), pair.path.faces.end());
      }
      pair.length_m = pair.path.length;
      out.pairs.push_back(std::move(pair));
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace coverpath
