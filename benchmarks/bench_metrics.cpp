// The evaluation stage: coverage and overlap of our plan (l1n, the paper's
// energy, and plain CVT l2) against the random-viewpoint baseline with the same
// number of viewpoints (bl) and three times as many (bl3), on the Bunny, with
// the paper's parameters. Then the coverage target: the paper's method beside
// fill-in (a) and shape (b), through the view stage, on the Bunny, igea and
// three printed parts (or the files given as arguments). Needs
// COVERPATH_TEST_MESHES.
#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/metrics/baseline.h"
#include "coverpath/pipeline.h"
#include "bench_support.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace {

// One part through the view stage with each method, a row each.
void coverage_target_rows(const std::filesystem::path& path) {
  using namespace coverpath;
  struct Method {
    const char* name;
    PlanOptions options;
  };
  // Each coverage method as it was before its aims moved into the gaps
  // ("-fixed") and as it is; the default also as it was before redundant
  // shots were left out ("-all") and before the plan was tightened
  // ("-loose").
  std::vector<Method> methods(7);
  methods[0].name = "paper";
  use_paper_method(methods[0].options);
  methods[1].name = "fill-in-fixed";
  use_coverage_method(methods[1].options, CoverageMethod::kFillIn);
  methods[1].options.fill_in.move_passes = 0;
  methods[2].name = "fill-in";
  use_coverage_method(methods[2].options, CoverageMethod::kFillIn);
  methods[3].name = "shape-fixed";
  use_coverage_method(methods[3].options, CoverageMethod::kShape);
  methods[3].options.fill_in.move_passes = 0;
  methods[4].name = "shape-all";
  use_coverage_method(methods[4].options, CoverageMethod::kShape);
  methods[4].options.fill_in.drop_redundant = false;
  methods[5].name = "shape-loose";
  use_coverage_method(methods[5].options, CoverageMethod::kShape);
  methods[5].options.fill_in.tighten_rounds = 0;
  methods[6].name = "shape";
  use_coverage_method(methods[6].options, CoverageMethod::kShape);
  for (Method& method : methods) {
    method.options.stages = {Stage::kMesh, Stage::kSegment, Stage::kView};
    const bench::Stopwatch watch;
    const PlanResult r = run_plan(path, method.options);
    const double seconds = watch.seconds();
    const double bound = method.options.nozzle.covering_bound(r.input.mesh.total_area());
    const std::size_t fill = r.fill_in ? r.fill_in->shots.size() : 0;
    const double unblowable = unblowable_share(r).coverage_pct;
    std::printf("  %-30s %-13s %5d + %4zu - %3d %6.2f %8.1f%% %7.1f%% %8.2f%% %8.2f%% %8.2f%% %8.2f%% %7.2fs\n",
                path.filename().c_str(), method.name, r.ccvt_clusters, fill, r.redundant_viewpoints,
                static_cast<double>(r.view->viewpoints.size()) / bound, r.coverage->coverage_pct,
                r.planned_coverage->overlap_pct, r.planned_coverage->coverage_pct, planned_or_unblowable_pct(r),
                unblowable, r.segmentation->metrics.f_unreach_pct, seconds);
  }
}

}  // namespace

int main(int argc, char** argv) {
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

  // The coverage target (docs/metrics.md): viewpoints as segmented + fill-in,
  // and over the hexagonal covering's bound; overlap and planned are the
  // planned viewpoints'; +unbl. counts the unblowable area as done.
  std::printf("\ncoverage target 99.5 %%: the paper's method, (a) fill-in, (b) shape\n");
  std::printf("  %-30s %-13s %18s %6s %9s %8s %9s %9s %9s %9s %8s\n", "part", "method", "VPs (+fill -red.)", "/bound", "coverage",
              "overlap", "planned", "+unbl.", "unblow.", "F_unr.", "time");
  std::vector<std::filesystem::path> parts;
  for (int i = 1; i < argc; ++i) parts.emplace_back(argv[i]);
  if (parts.empty()) {
    for (const char* name : {"bun_zipper.ply", "igea.ply", "prusa_fan_shroud.stl", "prusa_extruder_body.stl",
                             "prusa_spool_holder.stl"}) {
      parts.push_back(dir / name);
    }
  }
  for (const auto& part : parts) coverage_target_rows(part);

  // The whole plan (every stage, the default cell), the paper's method
  // beside the default: issue 12 lets the coverage target cost at most 25 %.
  if (argc == 1) {
    std::printf("\nthe Bunny's whole plan (default cell): seconds per stage\n");
    PlanOptions paper, now;
    use_paper_method(paper);
    double total[2] = {0.0, 0.0};
    int k = 0;
    for (const PlanOptions* o : {&paper, &now}) {
      const PlanResult r = run_plan(dir / "bun_zipper.ply", *o);
      std::printf("  %-7s", k == 0 ? "paper" : "default");
      for (const StageTiming& t : r.timings) {
        std::printf(" %s %.2f", t.stage.c_str(), t.seconds);
        total[k] += t.seconds;
      }
      std::printf("  total %.2f s, %zu viewpoints, delivered %.1f %%\n", total[k], r.view->viewpoints.size(),
                  r.delivered_coverage ? r.delivered_coverage->coverage_pct : 0.0);
      ++k;
    }
    std::printf("  the default takes %+.0f %% over the paper's method\n", 100.0 * (total[1] / total[0] - 1.0));
  }
  return 0;
}
