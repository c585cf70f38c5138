// coverpath plan: the whole pipeline, from a mesh file to a folder of artifacts.
#include "cli.h"
#include "mesh_options.h"

#include "coverpath/io/artifacts.h"
#include "coverpath/pipeline.h"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <memory>

namespace coverpath::cli {

Runner add_plan_command(CLI::App& app, const GlobalFlags& flags) {
  auto* command = app.add_subcommand("plan", "Run every stage on a part and write the artifacts to OUT");
  struct Args {
    MeshInput input;
    std::string out;
    bool force = false;
  };
  auto args = std::make_shared<Args>();
  args->input.add_to(*command);
  command->add_option("-o,--out", args->out, "Output folder (created if missing)")->required();
  command->add_flag("--force", args->force, "Write into a non-empty output folder");
  return [args, &flags]() {
    PlanOptions options;
    options.read = args->input.read_options();
    // Refuse a bad output folder before any work is done.
    prepare_output_dir(args->out, args->force);
    Progress progress(flags);
    const PlanResult result =
        run_plan(args->input.path, options, [&](std::string_view stage, double f) { progress.update(stage, f); });
    spdlog::info("{}: {} faces, units {} ({})", result.input.path.string(), result.input.mesh.num_faces(),
                 to_string(result.input.units), result.input.units_reason);
    write_plan_artifacts(result, options, args->out);
    if (!flags.quiet) {
      std::printf("coverpath plan: %s (%d faces, %s)\n", result.input.path.c_str(), result.input.mesh.num_faces(),
                  result.input.units_reason.c_str());
      std::printf("outputs in %s/\n  report.json\n", std::filesystem::path(args->out).c_str());
    }
    return 0;
  };
}

}  // namespace coverpath::cli
