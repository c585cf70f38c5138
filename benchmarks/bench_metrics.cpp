// The evaluation stage: coverage and overlap of our plan (l1n, the paper's
// energy, and plain CVT l2) against the random-viewpoint baseline with the same
// number of viewpoints (bl) and three times as many (bl3), on the Bunny, with
// the paper's parameters. Needs COVERPATH_TEST_MESHES.
#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/metrics/baseline.h"
#include "bench_support.h"

#include <cstdio>

int main() {
  using namespace coverpath;
  const auto dir = bench::mesh_dir_or_exit("bench_metrics");
  const LoadedMesh loaded = read_mesh(dir / "bun_zipper.ply");
  const TriMesh& mesh = loaded.mesh;
  const double r = 0.005 * 1.4142135623730951;
  std::printf("bun_zipper.ply: %d faces, r_c = %.5f m\n", mesh.num_faces(), r);
  std::printf("  %-5s %6s %9s %9s %9s %9s %9s\n", "", "VPs", "coverage", "overlap", "RSD", "F_unreach", "time");
  std::int64_t m = 0;
  for (const CcvtMetric metric : {CcvtMetric::kL1n, CcvtMetric::kL2}) {
    const bench::Stopwatch watch;
    CcvtOptions o;
    o.metric = metric;
    const Segmentation seg = segment_ccvt(mesh, o);
    const ClusterGeodesics g = cluster_geodesics(mesh, seg, {.exact_radius_m = r});
    const auto counts = coverage_counts(mesh.num_faces(), g.patch_faces, g.patch_distances, r);
    const CoverageMetrics c = coverage_metrics(mesh, counts, static_cast<std::int64_t>(seg.clusters.size()));
    m = static_cast<std::int64_t>(seg.clusters.size());
    std::printf("  %-5s %6lld %8.1f%% %8.1f%% %8.1f%% %8.2f%% %8.2fs\n", to_string(metric),
                static_cast<long long>(c.viewpoints), c.coverage_pct, c.overlap_pct, seg.metrics.rsd_pct,
                seg.metrics.f_unreach_pct, watch.seconds());
  }
  for (const int times : {1, 3}) {
    const Baseline b = random_viewpoint_baseline(mesh, {.viewpoints = static_cast<std::int32_t>(times * m), .radius_m = r});
    // RSD and F_unreach of its nearest-viewpoint clusters (baseline.h).
    std::printf("  %-5s %6lld %8.1f%% %8.1f%% %8.1f%% %8.2f%% %8.2fs  (%lld candidates)\n", times == 1 ? "bl" : "bl3",
                static_cast<long long>(b.coverage.viewpoints), b.coverage.coverage_pct, b.coverage.overlap_pct,
                b.clusters.rsd_pct, b.clusters.f_unreach_pct, b.seconds, static_cast<long long>(b.candidates));
  }
  return 0;
}
