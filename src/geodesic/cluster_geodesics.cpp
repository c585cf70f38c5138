#include "coverpath/geodesic/cluster_geodesics.h"

#include "coverpath/geodesic/wavefront_geodesic.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <queue>
#include <span>
#include <tuple>

namespace coverpath {
namespace {

// The faces of `patch` a shortest path from z_i to an adjacent generator can
// touch. U_j, an upper bound of the patch geodesic to z_j, comes from Dijkstra
// over the patch's faces along true surface paths (z_i to its face centroid,
// centroid to centroid through the midpoint of the shared edge, centroid to
// z_j). A face no such path can reach is dropped (see below).
std::vector<std::int32_t> crop_patch(const TriMesh& mesh, const Segmentation& seg, std::int32_t i,
                                     std::span<const std::int32_t> to, const std::vector<std::int32_t>& patch,
                                     double exact_radius, std::vector<std::int32_t>& local) {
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
  // Only the targets' faces need their bound: Dijkstra stops once they are settled.
  std::vector<std::int32_t> unsettled;
  for (const std::int32_t j : to) unsettled.push_back(local[seg.clusters[j].generator_face]);
  std::erase(unsettled, -1);
  while (!heap.empty() && !unsettled.empty()) {
    const auto [d, k] = heap.top();
    heap.pop();
    if (d > dist[k]) continue;
    std::erase(unsettled, k);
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
  for (const std::int32_t j : to) {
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

// Which end measures each adjacent pair: a sweep's cost grows with the
// square of its radius, so the pairs, longest first (by the straight
// distance between the generators), go to an end that already sweeps that
// far, else to the end with more pairs still unplaced (then the lower id).
// Per cluster, the neighbours it measures, ascending.
std::vector<std::vector<std::int32_t>> assign_pairs(const Segmentation& seg) {
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  struct Pair {
    double length;
    std::int32_t a, b;
  };
  std::vector<Pair> pairs;
  for (std::int32_t i = 0; i < m; ++i) {
    for (const std::int32_t j : seg.clusters[i].neighbors)
      if (j > i) pairs.push_back({(seg.clusters[i].generator - seg.clusters[j].generator).norm(), i, j});
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
    return x.length != y.length ? x.length > y.length : std::tie(x.a, x.b) < std::tie(y.a, y.b);
  });
  std::vector<double> radius(static_cast<std::size_t>(m), 0.0);
  std::vector<std::int32_t> unplaced(static_cast<std::size_t>(m));
  for (std::int32_t i = 0; i < m; ++i) unplaced[i] = static_cast<std::int32_t>(seg.clusters[i].neighbors.size());
  std::vector<std::vector<std::int32_t>> to(static_cast<std::size_t>(m));
  for (const Pair& p : pairs) {
    // Longest first: a radius already set is at least this pair's length.
    bool from_a = radius[p.a] != radius[p.b] ? radius[p.a] > radius[p.b] : unplaced[p.a] >= unplaced[p.b];
    const std::int32_t from = from_a ? p.a : p.b;
    to[from].push_back(from_a ? p.b : p.a);
    radius[from] = std::max(radius[from], p.length);
    --unplaced[p.a], --unplaced[p.b];
  }
  for (auto& t : to) std::sort(t.begin(), t.end());
  return to;
}

ClusterGeodesics cluster_geodesics(const TriMesh& mesh, const Segmentation& seg, const ClusterGeodesicsOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  std::vector<std::vector<std::int32_t>> faces_of_cluster(m);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) faces_of_cluster[seg.face_cluster[f]].push_back(f);

  ClusterGeodesics out;
  out.patch_faces.resize(m);
  out.patch_distances.resize(m);
  std::vector<std::int64_t> duplicates(m, 0), sweep_bytes(m, 0), cropped(m, 0), patch_size(m, 0);
  tbb::enumerable_thread_specific<std::vector<std::int32_t>> scratch(
      [&] { return std::vector<std::int32_t>(static_cast<std::size_t>(mesh.num_faces()), -1); });
  // Without patch distances to keep, only the adjacent generators matter:
  // the patches are cropped, and the sweeps stop, for those alone.
  const double exact_radius = options.keep_patch_distances ? options.exact_radius_m : 0.0;
  // One sweep from z_i to the generators `to` (its neighbours), on the faces
  // of V_i, its neighbours and theirs (so a path between two neighbours may
  // use either's patch): the paths, in the order of `to`.
  auto sweep = [&](std::int32_t i, const std::vector<std::int32_t>& to, bool keep) {
    const Cluster& ci = seg.clusters[i];
    std::vector<std::optional<GeodesicPath>> paths;
    if (to.empty() && !keep) return paths;
    std::vector<std::int32_t> patch = cluster_patch(seg, i, faces_of_cluster);
    std::vector<std::int32_t> swept = patch;
    for (const std::int32_t j : options.both_ends ? std::span<const std::int32_t>{} : std::span<const std::int32_t>(to)) {
      for (const std::int32_t k : seg.clusters[j].neighbors) {
        if (k != i && !std::binary_search(ci.neighbors.begin(), ci.neighbors.end(), k))
          swept.insert(swept.end(), faces_of_cluster[k].begin(), faces_of_cluster[k].end());
      }
    }
    std::sort(swept.begin(), swept.end());
    swept.erase(std::unique(swept.begin(), swept.end()), swept.end());
    patch_size[i] = static_cast<std::int64_t>(swept.size());
    const std::vector<std::int32_t> used =
        options.crop_patches ? crop_patch(mesh, seg, i, to, swept, exact_radius, scratch.local()) : swept;
    cropped[i] = static_cast<std::int64_t>(used.size());
    // Swept until r_c (when its distances are kept) and every target are settled.
    std::vector<SurfacePoint> targets;
    targets.reserve(to.size());
    for (const std::int32_t j : to) targets.push_back({seg.clusters[j].generator_face, seg.clusters[j].generator_barycentric});
    auto measure = [&](auto& geo, std::int64_t left_out) {
      duplicates[i] = left_out;
      geo.set_source({ci.generator_face, ci.generator_barycentric}, exact_radius, targets);
      for (const SurfacePoint& t : targets) paths.push_back(geo.path(t));
      if (keep) {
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
    return paths;
  };

  // Each pair from one end, on the faces of both ends' patches: no shorter
  // path is found from the other end (the cropping keeps every face that a
  // path no longer than the Dijkstra bound can touch).
  std::vector<std::vector<std::int32_t>> to;
  if (options.both_ends) {
    for (const Cluster& c : seg.clusters) to.push_back(c.neighbors);
  } else {
    to = assign_pairs(seg);
  }
  std::vector<std::vector<std::optional<GeodesicPath>>> runs(m);
  std::atomic<std::int32_t> done{0};
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, m, 1), [&](const auto& range) {
    for (std::int32_t i = range.begin(); i != range.end(); ++i) {
      if (options.on_progress) options.on_progress(static_cast<double>(done++) / m);
      runs[i] = sweep(i, to[i], options.keep_patch_distances);
    }
  });

  for (std::int32_t i = 0; i < m; ++i) {
    out.duplicate_faces += duplicates[i];
    out.largest_sweep_bytes = std::max(out.largest_sweep_bytes, sweep_bytes[i]);
    out.cropped_faces_total += cropped[i];
    out.patch_faces_total += patch_size[i];
  }
  // The pairs in (a, b) order, each path from a to b.
  for (std::int32_t i = 0; i < m; ++i) {
    for (const std::int32_t j : seg.clusters[i].neighbors) {
      if (j < i) continue;
      auto run = [&](std::int32_t a, std::int32_t b) -> std::optional<GeodesicPath>* {
        const auto k = std::lower_bound(to[a].begin(), to[a].end(), b) - to[a].begin();
        return k < std::ssize(to[a]) && to[a][k] == b ? &runs[a][static_cast<std::size_t>(k)] : nullptr;
      };
      std::optional<GeodesicPath>* ij = run(i, j);
      std::optional<GeodesicPath>* ji = run(j, i);
      // The one measured, or (both ends) the shorter.
      const bool from_i = ij && (!ji || !*ji || (*ij && (*ij)->length <= (*ji)->length));
      std::optional<GeodesicPath>& path = from_i ? *ij : *ji;
      if (!path) {
        ++out.unreachable_pairs;
        continue;
      }
      if (!from_i) {
        std::reverse(path->points.begin(), path->points.end());
        std::reverse(path->faces.begin(), path->faces.end());
      }
      AdjacentPair pair{i, j, path->length, std::move(*path)};
      out.pairs.push_back(std::move(pair));
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace coverpath
