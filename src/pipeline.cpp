#include "coverpath/pipeline.h"

#include "coverpath/io/artifacts.h"
#include "coverpath/io/json.h"
#include "coverpath/version.h"

#include <chrono>

namespace coverpath {
namespace {

class Stopwatch {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

void report_progress(const ProgressFn& progress, std::string_view stage, double fraction) {
  if (progress) progress(stage, fraction);
}

}  // namespace

PlanResult run_plan(const std::filesystem::path& mesh_path, const PlanOptions& options,
                    const ProgressFn& progress) {
  PlanResult result;
  {
    report_progress(progress, "read mesh", 0.0);
    Stopwatch watch;
    result.input = read_mesh(mesh_path, options.read);
    result.timings.push_back({"read_mesh", watch.seconds()});
    report_progress(progress, "read mesh", 1.0);
  }
  result.repaired_report = options.read.repair ? analyze_mesh(result.input.mesh) : result.input.report;
  return result;
}

void write_plan_artifacts(const PlanResult& result, const PlanOptions& options,
                          const std::filesystem::path& out_dir) {
  Json report;
  report["tool"] = "coverpath";
  report["version"] = kVersion;
  report["input"] = input_to_json(result.input);
  report["mesh"] = to_json(result.input.report);
  if (options.read.repair) report["mesh_after_repair"] = to_json(result.repaired_report);
  report["parameters"] = {
      {"units", to_string(options.read.units)},
      {"repair", options.read.repair},
      {"auto_mm_diagonal_threshold", options.read.auto_mm_diagonal_threshold},
  };
  Json timings = Json::object();
  double total = 0.0;
  for (const auto& t : result.timings) {
    timings[t.stage] = t.seconds;
    total += t.seconds;
  }
  timings["total"] = total;
  report["timings_s"] = timings;
  write_file_atomic(out_dir / "report.json", dump_json(report));
}

}  // namespace coverpath
