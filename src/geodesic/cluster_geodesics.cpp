#include "coverpath/geodesic/cluster_geodesics.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <map>

namespace coverpath {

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
  std::vector<std::int64_t> rejected(m, 0);
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, m, 1), [&](const auto& range) {
    for (std::int32_t i = range.begin(); i != range.end(); ++i) {
      const Cluster& ci = seg.clusters[i];
      std::vector<std::int32_t> patch = cluster_patch(seg, i, faces_of_cluster);
      ExactGeodesic geo(mesh, patch);
      rejected[i] = geo.num_rejected_faces();
      if (!geo.contains(ci.generator_face)) {
        runs[i].assign(ci.neighbors.size(), std::nullopt);
        continue;
      }
      geo.set_source({ci.generator_face, ci.generator_barycentric});
      for (const std::int32_t j : ci.neighbors) {
        const Cluster& cj = seg.clusters[j];
        runs[i].push_back(geo.path({cj.generator_face, cj.generator_barycentric}));
      }
      if (options.keep_patch_distances) {
        const std::vector<double> d = geo.distances_to_centroids(patch);
        out.patch_distances[i].assign(d.begin(), d.end());
        out.patch_faces[i] = std::move(patch);
      }
    }
  });

  for (std::int32_t i = 0; i < m; ++i) {
    out.rejected_faces += rejected[i];
    out.patch_faces_total += static_cast<std::int64_t>(out.patch_faces[i].size());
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
