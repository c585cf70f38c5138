#pragma once
// Shared pieces of the command-line tool: global flags, progress display and
// the registration hook every subcommand file provides. No algorithm code.

#include <CLI/CLI.hpp>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace coverpath::cli {

struct GlobalFlags {
  int verbosity = 0;  // -v, -vv
  bool quiet = false;
  int threads = 0;  // --threads: worker threads (0: every core)
};

// Progress on stderr without --quiet: for a terminal a bar, once a stage has
// run for more than a second; otherwise (a log) a line every 5 s once a
// stage has run for 2 s.
class Progress {
 public:
  explicit Progress(const GlobalFlags& flags);
  ~Progress();
  void update(std::string_view stage, double fraction);

 private:
  void clear_line();
  void tick();
  bool enabled_ = false, terminal_ = false;
  bool drawn_ = false, finished_ = false, stopping_ = false;
  int lines_ = 0;  // printed for this stage, without a terminal
  double fraction_ = 0.0;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_, last_draw_, last_line_;
  std::mutex mutex_;  // stages report from worker threads
  std::condition_variable wake_;
  std::thread ticker_;
};

// Stopping safely (stop.cpp). SIGINT and SIGTERM end the process within a
// moment, with exit code 130 or 143, never half-way through writing a file.
// While a command writes into an output folder, the folder holds the marker
// kIncompleteMarker, which says how the run ended when it did not finish.
inline constexpr const char* kIncompleteMarker = "INCOMPLETE.txt";
// Called first in main(), before any thread is started.
void install_stop_handling();
// A function run when SIGINT or SIGTERM arrives, before the process ends
// (`coverpath batch` stops the parts it runs); async use: keep it short.
void set_stop_hook(void (*hook)());
// Puts the marker into `dir` (and removes an earlier run's report.json).
void begin_output(const std::filesystem::path& dir, const std::string& command);
// The stage now running, for the marker.
void note_stage(std::string_view stage);
// Removes the marker when the run finished (`error` empty) or failed before
// writing any artifact; otherwise the marker says what failed.
void end_output(bool wrote_artifacts, const std::string& error);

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
Runner add_batch_command(CLI::App& app, const GlobalFlags& flags);

}  // namespace coverpath::cli
