// report.html: the time to write the page and its size, for the Bunny's full
// plan (every stage, the default cell) and the largest shared mesh (igea,
// segmentation only). Needs COVERPATH_TEST_MESHES.
#include "coverpath/report/html_report.h"
#include "bench_support.h"

#include <algorithm>
#include <cstdio>

namespace {

using namespace coverpath;

void measure(const char* name, const PlanResult& result, const PlanOptions& options) {
  const Json report = {{"tool", "coverpath"}};
  double best = 1e30;
  std::string html;
  for (int run = 0; run < 3; ++run) {
    const bench::Stopwatch watch;
    html = plan_report_html(result, options, report);
    best = std::min(best, watch.seconds());
  }
  const Json data = plan_report_data(result, options, report);
  const double mesh_mb = 1e-6 * static_cast<double>(data["mesh"]["vertices"]["base64"].get<std::string>().size() +
                                                    data["mesh"]["faces"]["base64"].get<std::string>().size());
  std::printf("  %-16s %8d faces  page %6.2f MB (mesh %5.2f MB)  written in %6.1f ms (best of 3)\n", name,
              result.input.mesh.num_faces(), 1e-6 * static_cast<double>(html.size()), mesh_mb, 1e3 * best);
}

}  // namespace

int main() {
  const auto dir = bench::mesh_dir_or_exit("bench_report");
  std::printf("report.html (2 cores):\n");
  {
    PlanOptions options;
    const PlanResult result = run_plan(dir / "bun_zipper.ply", options);
    measure("bun_zipper.ply", result, options);
  }
  {
    PlanOptions options;
    options.stages = {Stage::kMesh, Stage::kSegment};
    options.segment.num_clusters = 150;
    const PlanResult result = run_plan(dir / "igea.ply", options);
    measure("igea.ply", result, options);
  }
  return 0;
}
