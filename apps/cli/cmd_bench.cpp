// coverpath bench table1: the paper's Table I on the given meshes.
#include "cli.h"
#include "mesh_options.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/metrics/table1.h"
#include "coverpath/pipeline.h"
#include "coverpath/report/html_report.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace coverpath::cli {

namespace {

// One mesh planned to the target through the view stage (and the robot's).
template <typename Args>
CoverageTargetRow coverage_target_row(const std::string& path, const std::string& label, const Args& args) {
  PlanOptions options;
  options.read.units = parse_units(args.units);
  options.segment.seed = args.options.seed;
  options.coverage_target_pct = args.coverage_target_pct;
  use_coverage_method(options, parse_coverage_method(args.coverage_method));
  options.stages = {Stage::kMesh, Stage::kSegment, Stage::kView};
  if (args.delivered) options.stages.insert({Stage::kTour, Stage::kRobot});
  const auto start = std::chrono::steady_clock::now();
  const PlanResult r = run_plan(path, options);
  CoverageTargetRow row;
  row.mesh = label;
  row.method = args.coverage_method;
  row.target_pct = args.coverage_target_pct;
  row.segmented = r.ccvt_clusters;
  row.fill_in = r.fill_in ? static_cast<std::int64_t>(r.fill_in->shots.size()) : 0;
  row.covering_bound = options.nozzle.covering_bound(r.input.mesh.total_area());
  row.coverage_pct = r.coverage->coverage_pct;
  row.overlap_pct = r.coverage->overlap_pct;
  row.planned_pct = r.planned_coverage->coverage_pct;
  row.planned_overlap_pct = r.planned_coverage->overlap_pct;
  row.planned_or_unblowable_pct = planned_or_unblowable_pct(r);
  row.unblowable_pct = unblowable_share(r).coverage_pct;
  if (r.delivered_coverage) row.delivered_pct = r.delivered_coverage->coverage_pct;
  row.f_unreach_pct = r.segmentation->metrics.f_unreach_pct;
  row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return row;
}

}  // namespace

Runner add_bench_command(CLI::App& app, const GlobalFlags& flags) {
  auto* bench = app.add_subcommand("bench", "Benchmarks that reproduce the paper's tables");
  bench->require_subcommand(1);
  auto* table1 = bench->add_subcommand(
      "table1", "Table I: coverage, overlap, RSD, F_unreach of l1, l2, l1n, l2n, bl, bl3 per mesh; write to OUT");
  struct Args {
    std::vector<std::string> meshes;
    std::string units = "auto";
    std::string out;
    bool force = false;
    double coverage_target_pct = 99.5;
    std::string coverage_method = "shape";
    bool delivered = false;
    Table1Options options;
  };
  auto args = std::make_shared<Args>();
  table1->add_option("MESH", args->meshes, "Triangle meshes")->required();
  table1->add_option("--units", args->units, "Units of the files: m, mm, cm, in or auto")
      ->check(CLI::IsMember(unit_names()));
  table1->add_option("-o,--out", args->out, "Output folder")->required();
  table1->add_flag("--force", args->force, "Write into a non-empty output folder");
  table1->add_option("--seed", args->options.seed, "Random seed (default 1)");
  table1->add_option("--coverage-target", args->coverage_target_pct,
                     "Also plan each mesh to this planned coverage, in % (default 99.5; 0: the paper's table only)")
      ->check(CLI::Range(0.0, 100.0));
  table1->add_option("--coverage-method", args->coverage_method, "How: shape (default) or fill-in (docs/metrics.md)")
      ->check(CLI::IsMember({"shape", "fill-in"}));
  table1->add_flag("--delivered", args->delivered,
                   "Run the robot stage too, for the delivered coverage (the default cell; slower)");
  return [args, &flags, table1]() {
    if (!table1->parsed()) return exit_code(ErrorKind::kUsage);
    prepare_output_dir(args->out, args->force);
    std::vector<Table1Row> rows;
    std::vector<CoverageTargetRow> target_rows;
    for (const std::string& path : args->meshes) {
      const LoadedMesh mesh = read_mesh(path, {.units = parse_units(args->units)});
      if (!flags.quiet) std::printf("table1: %s (%d faces)\n", path.c_str(), mesh.mesh.num_faces());
      // Rows are told apart by the file name, or the path as given when two
      // inputs share a name.
      const auto name = std::filesystem::path(path).filename();
      const bool shared_name = std::count_if(args->meshes.begin(), args->meshes.end(), [&](const std::string& other) {
                                 return std::filesystem::path(other).filename() == name;
                               }) > 1;
      for (Table1Row& r : table1_rows(mesh, args->options)) {
        if (shared_name) r.mesh = path;
        if (!flags.quiet) {
          std::printf("  %-4s %6lld viewpoints  coverage %5.1f %%  overlap %5.1f %%  %.2f s\n", r.method.c_str(),
                      static_cast<long long>(r.coverage.viewpoints), r.coverage.coverage_pct, r.coverage.overlap_pct,
                      r.seconds);
        }
        rows.push_back(std::move(r));
      }
      if (args->coverage_target_pct > 0.0) {
        target_rows.push_back(coverage_target_row(path, shared_name ? path : name.string(), *args));
        const CoverageTargetRow& t = target_rows.back();
        if (!flags.quiet) {
          char delivered[48] = "";
          if (t.delivered_pct) std::snprintf(delivered, sizeof delivered, "  delivered %5.1f %%", *t.delivered_pct);
          std::printf("  %-4s %6lld viewpoints  planned %5.1f %% (with the unblowable %5.1f %%)%s  %.2f s\n",
                      t.method.c_str(), static_cast<long long>(t.segmented + t.fill_in), t.planned_pct,
                      t.planned_or_unblowable_pct, delivered, t.seconds);
        }
      }
    }
    std::string markdown = table1_markdown(rows);
    if (!target_rows.empty()) markdown += coverage_target_markdown(target_rows);
    write_file_atomic(std::filesystem::path(args->out) / "table1.md", markdown);
    Json json = table1_json(rows, args->options);
    if (!target_rows.empty()) {
      json["coverage_target"] = coverage_target_json(target_rows);
      json["parameters"]["coverage_target_pct"] = args->coverage_target_pct;
      json["parameters"]["coverage_method"] = args->coverage_method;
    }
    const std::filesystem::path out(args->out);
    write_file_atomic(out / "table1.json", dump_json(json));
    write_file_atomic(out / "report.html", table1_report_html(json, "Table I on " + std::to_string(args->meshes.size()) +
                                                                     (args->meshes.size() == 1 ? " mesh" : " meshes")));
    if (!flags.quiet) {
      std::printf("outputs in %s: table1.md, table1.json, report.html\nreport: %s\n", args->out.c_str(),
                  std::filesystem::absolute(out / "report.html").lexically_normal().c_str());
    }
    return 0;
  };
}

}  // namespace coverpath::cli
