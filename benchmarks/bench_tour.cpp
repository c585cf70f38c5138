// The geodesic coverage tour (Algorithm 1) on catalogue meshes: patch
// geodesics, Dijkstra, TSP and its gap to the Held–Karp bound, and, on the
// Bunny, the whole-mesh exact geodesic cost that the decomposition avoids.
// Needs COVERPATH_TEST_MESHES. Targets: Bunny geodesic stage <= 2 s (issue 4), <= 0.35 s and igea <= 8 s (issue 14);
// gap <= 1 % for m <= 1000 within the default budget.
#include "coverpath/geodesic/cgal_geodesic.h"
#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/tour/coverage_tour.h"
#include "bench_support.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace {

namespace fs = std::filesystem;

struct Row {
  const char* mesh;
  std::int32_t clusters;  // 0: from the default nozzle
};

}  // namespace

int main() {
  const fs::path dir = coverpath::bench::mesh_dir_or_exit("bench_tour");
  const Row rows[] = {{"bun_zipper.ply", 0}, {"armadillo.ply", 300}, {"igea.ply", 0}, {"prusa_fan_shroud.stl", 0}};
  std::printf("%-22s %7s %5s %6s %9s %10s %11s %8s %8s %8s %8s\n", "mesh", "faces", "m", "pairs", "patch_fc", "geodesic_s",
              "dijkstra_s", "tsp_s", "stage_s", "gap_%", "length_m");
  for (const Row& row : rows) {
    const fs::path path = dir / row.mesh;
    if (!fs::exists(path)) continue;
    const coverpath::LoadedMesh loaded = coverpath::read_mesh(path);
    const coverpath::Segmentation seg = coverpath::segment_ccvt(loaded.mesh, {.num_clusters = row.clusters});
    // Each pair from both ends on its own patch (the method before), then once on both patches (today's).
    for (const bool both : {true, false}) {
      const coverpath::bench::Stopwatch watch;
      const coverpath::ClusterGeodesics g =
          coverpath::cluster_geodesics(loaded.mesh, seg, {.keep_patch_distances = false, .both_ends = both});
      const coverpath::CoverageTour tour = coverpath::coverage_tour(loaded.mesh, seg, g);
      const double stage = watch.seconds();
      std::printf("%-22s %7d %5zu %6zu %9.0f %10.3f %11.3f %8.3f %8.3f %8.3f %8.4f  %s\n", row.mesh,
                  loaded.mesh.num_faces(), seg.clusters.size(), g.pairs.size(),
                  double(g.patch_faces_total) / seg.clusters.size(), g.seconds, tour.seconds_dijkstra, tour.seconds_tsp,
                  stage, tour.gap_pct, tour.length_m, both ? "both ends, own patches" : "once, both patches");
    }
  }

  // Whole-mesh exact geodesics on the Bunny, for a few sources.
  const fs::path bunny = dir / "bun_zipper.ply";
  if (!fs::exists(bunny)) return 0;
  const coverpath::LoadedMesh loaded = coverpath::read_mesh(bunny);
  const coverpath::Segmentation seg = coverpath::segment_ccvt(loaded.mesh);
  const coverpath::ClusterGeodesics g = coverpath::cluster_geodesics(loaded.mesh, seg);
  coverpath::CgalGeodesic whole(loaded.mesh);
  const int sources = 4;
  double seconds = 0.0, worst = 1.0;
  int compared = 0, equal = 0;
  for (int s = 0; s < sources; ++s) {
    const auto& c = seg.clusters[static_cast<std::size_t>(s) * seg.clusters.size() / sources];
    const coverpath::bench::Stopwatch watch;
    whole.set_source({c.generator_face, c.generator_barycentric});
    seconds += watch.seconds();
    for (const auto& p : g.pairs) {
      if (p.a != c.id && p.b != c.id) continue;
      const auto& other = seg.clusters[p.a == c.id ? p.b : p.a];
      const double dw = *whole.distance({other.generator_face, other.generator_barycentric});
      ++compared;
      equal += std::abs(p.length_m - dw) <= 1e-9 * dw;
      worst = std::max(worst, p.length_m / dw);
    }
  }
  const double per_source = seconds / sources;
  const auto m = static_cast<double>(seg.clusters.size());
  std::printf("\nBunny whole mesh (69,451 faces): %.3f s per exact single-source run (%d sources)\n", per_source, sources);
  std::printf("  extrapolated: m single-source runs %.1f s; m(m-1)/2 pair runs (the paper's count) %.0f s\n",
              per_source * m, per_source * m * (m - 1) / 2);
  std::printf("  decomposition: %.3f s, i.e. %.0fx faster than m whole-mesh runs\n", g.seconds, per_source * m / g.seconds);
  std::printf("  patch vs whole: %d of %d adjacent pairs equal to 1e-9 (%.1f %%), worst ratio %.6f\n", equal, compared,
              100.0 * equal / std::max(1, compared), worst);
  return 0;
}
