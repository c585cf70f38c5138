// The own exact geodesic kernel (WavefrontGeodesic) beside CGAL's
// Surface_mesh_shortest_path on the same cluster patches (a cluster and its
// neighbours, as Algorithm 1 uses them): from each generator to its
// neighbours' generators and to every centroid of the patch. One thread,
// the same answers checked. Needs COVERPATH_TEST_MESHES. Target (issue 14):
// own >= 4x CGAL on the Bunny and igea.
#include "coverpath/geodesic/cgal_geodesic.h"
#include "coverpath/core/nozzle.h"
#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/geodesic/exact_geodesic.h"
#include "coverpath/geodesic/wavefront_geodesic.h"
#include "coverpath/io/read_mesh.h"
#include "bench_support.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace coverpath;

struct Answers {
  std::vector<double> values;
  double seconds = 0.0;
  double windows = 0.0;   // own kernel: windows per patch
  double megabytes = 0.0; // own kernel: the largest sweep's memory
};

// `stop`: the own kernel sweeps only until the neighbours' generators and
// everything within r_c are settled (what Algorithm 1 and the coverage
// metrics ask of a patch); otherwise the whole patch, as CGAL does.
template <class Kernel>
Answers run(const TriMesh& mesh, const Segmentation& seg, const std::vector<std::vector<std::int32_t>>& patches,
            std::int32_t limit, bool stop) {
  Answers out;
  const bench::Stopwatch watch;
  for (std::int32_t i = 0; i < limit; ++i) {
    const Cluster& c = seg.clusters[static_cast<std::size_t>(i)];
    Kernel geo(mesh, patches[static_cast<std::size_t>(i)]);
    std::vector<SurfacePoint> targets;
    for (const std::int32_t j : c.neighbors) {
      const Cluster& cj = seg.clusters[static_cast<std::size_t>(j)];
      targets.push_back({cj.generator_face, cj.generator_barycentric});
    }
    if constexpr (std::is_same_v<Kernel, WavefrontGeodesic>) {
      if (stop) {
        geo.set_source({c.generator_face, c.generator_barycentric}, Nozzle::kDefaultRadius, targets);
      } else {
        geo.set_source({c.generator_face, c.generator_barycentric});
      }
    } else {
      geo.set_source({c.generator_face, c.generator_barycentric});
    }
    for (const SurfacePoint& t : targets) out.values.push_back(geo.distance(t).value_or(-1.0));
    const std::vector<double> d = geo.distances_to_centroids(patches[static_cast<std::size_t>(i)]);
    out.values.insert(out.values.end(), d.begin(), d.end());
    if constexpr (std::is_same_v<Kernel, WavefrontGeodesic>) {
      out.windows += static_cast<double>(geo.stats().windows) / limit;
      out.megabytes = std::max(out.megabytes, static_cast<double>(geo.stats().bytes) / 1e6);
    }
  }
  out.seconds = watch.seconds();
  return out;
}

}  // namespace

int main() {
  const fs::path dir = bench::mesh_dir_or_exit("bench_geodesic");
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  std::vector<std::string> lines;
  for (const char* name : {"bun_zipper.ply", "igea.ply", "prusa_fan_shroud.stl"}) {
    const fs::path path = dir / name;
    if (!fs::exists(path)) continue;
    const LoadedMesh loaded = read_mesh(path);
    const TriMesh& mesh = loaded.mesh;
    const Segmentation seg = segment_ccvt(mesh);
    const auto m = static_cast<std::int32_t>(seg.clusters.size());
    std::vector<std::vector<std::int32_t>> faces_of(static_cast<std::size_t>(m));
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) faces_of[static_cast<std::size_t>(seg.face_cluster[f])].push_back(f);
    std::vector<std::vector<std::int32_t>> patches(static_cast<std::size_t>(m));
    double patch_faces = 0.0;
    for (std::int32_t i = 0; i < m; ++i) {
      patches[static_cast<std::size_t>(i)] = cluster_patch(seg, i, faces_of);
      patch_faces += static_cast<double>(patches[static_cast<std::size_t>(i)].size()) / m;
    }
    // Every patch on the smaller meshes; CGAL takes minutes on all of igea's.
    const std::int32_t limit = mesh.num_faces() > 150000 ? std::min<std::int32_t>(m, 40) : m;
    const Answers cgal = run<CgalGeodesic>(mesh, seg, patches, limit, false);
    const Answers whole = run<WavefrontGeodesic>(mesh, seg, patches, limit, false);
    const Answers own = run<WavefrontGeodesic>(mesh, seg, patches, limit, true);
    // The same answers: everywhere for the whole sweep; for the stopped one,
    // at the neighbours' generators and wherever CGAL says within r_c.
    auto compare = [&](const Answers& a, bool stopped, std::size_t& differ) {
      double worst = 0.0;
      for (std::size_t k = 0; k < cgal.values.size(); ++k) {
        const double want = cgal.values[k], got = a.values[k];
        if (stopped && want > Nozzle::kDefaultRadius && got < 0.0) continue;
        if ((want < 0.0) != (got < 0.0)) {
          ++differ;
          continue;
        }
        if (want < 0.0) continue;
        const double rel = std::abs(want - got) / std::max(want, 1e-6);
        worst = std::max(worst, rel);
        differ += rel > 1e-9;
      }
      return worst;
    };
    std::size_t differ_whole = 0, differ_own = 0;
    const double worst_whole = compare(whole, false, differ_whole), worst_own = compare(own, true, differ_own);
    std::printf("%s: %d faces, %d of %d patches of %.0f faces on average, %zu distances\n", name, mesh.num_faces(), limit, m,
                patch_faces, cgal.values.size());
    std::printf("  cgal %.3f s, whole patch\n", cgal.seconds);
    std::printf("  own  %.3f s, whole patch (%.0f windows per patch, at most %.1f MB); worst relative difference %.2e, "
                "%zu beyond 1e-9\n",
                whole.seconds, whole.windows, whole.megabytes, worst_whole, differ_whole);
    std::printf("  own  %.3f s, stopped once the neighbours and r_c are settled (%.0f windows per patch, at most %.1f MB); "
                "worst relative difference %.2e, %zu beyond 1e-9\n",
                own.seconds, own.windows, own.megabytes, worst_own, differ_own);
    char line[256];
    std::snprintf(line, sizeof line, "%s: own %.3f s, cgal %.3f s, speedup %.1f x (whole patch: own %.3f s, %.1f x)", name,
                  own.seconds, cgal.seconds, cgal.seconds / own.seconds, whole.seconds, cgal.seconds / whole.seconds);
    lines.emplace_back(line);
  }
  for (const std::string& line : lines) std::printf("%s\n", line.c_str());
  return 0;
}
