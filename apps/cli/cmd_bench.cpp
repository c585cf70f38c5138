// coverpath bench table1: the paper's Table I on the given meshes.
#include "cli.h"
#include "mesh_options.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/metrics/table1.h"
#include "coverpath/report/html_report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace coverpath::cli {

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
    Table1Options options;
  };
  auto args = std::make_shared<Args>();
  table1->add_option("MESH", args->meshes, "Triangle meshes")->required();
  table1->add_option("--units", args->units, "Units of the files: m, mm, cm, in or auto")
      ->check(CLI::IsMember(unit_names()));
  table1->add_option("-o,--out", args->out, "Output folder")->required();
  table1->add_flag("--force", args->force, "Write into a non-empty output folder");
  table1->add_option("--seed", args->options.seed, "Random seed (default 1)");
  return [args, &flags, table1]() {
    if (!table1->parsed()) return exit_code(ErrorKind::kUsage);
    prepare_output_dir(args->out, args->force);
    std::vector<Table1Row> rows;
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
    }
    write_file_atomic(std::filesystem::path(args->out) / "table1.md", table1_markdown(rows));
    const Json json = table1_json(rows, args->options);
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
