#pragma once
// Shared pieces of the command-line tool: global flags, progress display and
// the registration hook every subcommand file provides. No algorithm code.

#include <CLI/CLI.hpp>

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace coverpath::cli {

struct GlobalFlags {
  int verbosity = 0;  // -v, -vv
  bool quiet = false;
  int threads = 0;  // --threads: worker threads (0: every core)
};

// A progress bar on stderr, drawn only for a terminal, without --quiet, and
// only once a stage has run for more than a second.
class Progress {
 public:
  explicit Progress(const GlobalFlags& flags);
  ~Progress();
  void update(std::string_view stage, double fraction);

 private:
  void clear_line();
  bool enabled_ = false;
  bool drawn_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_, last_draw_;
  std::mutex mutex_;  // stages report from worker threads
};

// Each subcommand file defines one of these; main.cpp calls them in order.
// The returned function runs the command and returns its exit code.
using Runner = std::function<int()>;
Runner add_info_command(CLI::App& app, const GlobalFlags& flags);
Runner add_plan_command(CLI::App& app, const GlobalFlags& flags);
Runner add_segment_command(CLI::App& app, const GlobalFlags& flags);
Runner add_tour_command(CLI::App& app, const GlobalFlags& flags);
Runner add_view_command(CLI::App& app, const GlobalFlags& flags);
Runner add_robot_command(CLI::App& app, const GlobalFlags& flags);
Runner add_bench_command(CLI::App& app, const GlobalFlags& flags);

}  // namespace coverpath::cli
