// coverpath: robot coverage planning on 3D surfaces. This file only parses the
// command line and turns exceptions into the documented exit codes.
#include "cli.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/version.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <exception>
#include <new>
#include <optional>

int main(int argc, char** argv) {
  using namespace coverpath;
  cli::install_stop_handling();
  CLI::App app{
      "coverpath: geometry-aware coverage path planning on 3D surfaces.\n"
      "Segments a part's mesh into nozzle-sized clusters, plans viewpoints, a geodesic\n"
      "coverage tour and a robot trajectory, and measures how good the plan is.",
      "coverpath"};
  app.set_version_flag("--version", std::string("coverpath ") + kVersion);
  app.require_subcommand(1);
  app.fallthrough();

  cli::GlobalFlags flags;
  app.add_flag("-v,--verbose", flags.verbosity, "More log output on stderr (-vv for debug)");
  app.add_flag("-q,--quiet", flags.quiet, "No progress bars and only errors on stderr");
  app.add_option("-j,--threads", flags.threads, "Worker threads (default: every core; the output is the same for any)")
      ->check(CLI::NonNegativeNumber);

  std::vector<std::pair<CLI::App*, cli::Runner>> commands;
  auto add = [&](auto factory) {
    const std::size_t before = app.get_subcommands({}).size();
    cli::Runner run = factory(app, flags);
    commands.emplace_back(app.get_subcommands({})[before], std::move(run));
  };
  add(cli::add_info_command);
  add(cli::add_segment_command);
  add(cli::add_tour_command);
  add(cli::add_view_command);
  add(cli::add_robot_command);
  add(cli::add_bench_command);
  add(cli::add_plan_command);
  add(cli::add_batch_command);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // CLI11 uses 0 for --help/--version; everything else is a usage error.
    return code == 0 ? 0 : exit_code(ErrorKind::kUsage);
  }

  auto logger = spdlog::stderr_color_mt("coverpath");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^%l%$: %v");
  spdlog::set_level(flags.quiet ? spdlog::level::err
                    : flags.verbosity >= 2 ? spdlog::level::debug
                    : flags.verbosity == 1 ? spdlog::level::info
                                           : spdlog::level::warn);

  // Results never depend on the thread count, only the wall time does.
  std::optional<tbb::global_control> threads;
  if (flags.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, flags.threads);

  try {
    for (auto& [command, run] : commands) {
      if (command->parsed()) return run();
    }
    return exit_code(ErrorKind::kUsage);
  } catch (const Error& e) {
    std::fprintf(stderr, "coverpath: error: %s\n", e.what());
    return exit_code(e.kind());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "coverpath: error: out of memory\n");
    return exit_code(ErrorKind::kSizeLimit);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coverpath: internal error: %s\nplease report this with the input file\n", e.what());
    return exit_code(ErrorKind::kInternal);
  }
}
