#include "cli.h"

#include "coverpath/io/artifacts.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

namespace coverpath::cli {
namespace {

namespace fs = std::filesystem;

struct Guard {
  std::mutex mutex;
  fs::path dir;  // empty: no output folder is being written
  std::string command, stage;
};

Guard& guard() {
  static Guard g;
  return g;
}

std::atomic<void (*)()> stop_hook{nullptr};

std::string marker_text(const std::string& command, const std::string& how) {
  return "coverpath " + command + " did not finish: " + how +
         ".\nThe files in this folder are each complete, but they are not a whole plan (report.json is written "
         "last, and only by a run that finishes). Run the command again.\n";
}

// Waits for SIGINT or SIGTERM (blocked in every thread) and ends the process:
// with the artifact lock held no file is half-written, the marker says how
// the run ended, and the exit code is 128 + the signal's number.
void watch(sigset_t signals) {
  int sig = 0;
  while (sigwait(&signals, &sig) != 0) {
  }
  if (void (*hook)() = stop_hook.load()) hook();
  {
    const std::lock_guard<std::recursive_mutex> writing(artifact_write_lock());
    Guard& g = guard();
    const std::lock_guard<std::mutex> lock(g.mutex);
    if (!g.dir.empty()) {
      const std::string how = std::string("stopped by ") + (sig == SIGINT ? "SIGINT" : "SIGTERM") +
                              (g.stage.empty() ? std::string() : " during the " + g.stage + " stage");
      try {
        write_file_atomic(g.dir / kIncompleteMarker, marker_text(g.command, how));
      } catch (...) {
        // The folder is gone or full: nothing more can be said there.
      }
    }
    std::fprintf(stderr, "\ncoverpath: stopped by %s\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
    std::fflush(nullptr);
    ::_exit(128 + sig);
  }
}

}  // namespace

void install_stop_handling() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  // Blocked here, before any worker thread exists, so every thread inherits it.
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::thread(watch, signals).detach();
}

void set_stop_hook(void (*hook)()) { stop_hook.store(hook); }

void begin_output(const fs::path& dir, const std::string& command) {
  Guard& g = guard();
  {
    const std::lock_guard<std::mutex> lock(g.mutex);
    g.dir = dir;
    g.command = command;
  }
  write_file_atomic(dir / kIncompleteMarker, marker_text(command, "it is still running, or was killed"));
  // A report of an earlier run here would claim a whole plan.
  std::error_code ignored;
  fs::remove(dir / "report.json", ignored);
}

void note_stage(std::string_view stage) {
  Guard& g = guard();
  const std::lock_guard<std::mutex> lock(g.mutex);
  if (g.stage != stage) g.stage.assign(stage);
}

void end_output(bool wrote_artifacts, const std::string& error) {
  Guard& g = guard();
  fs::path dir;
  std::string command;
  {
    const std::lock_guard<std::mutex> lock(g.mutex);
    dir = g.dir;
    command = g.command;
    g.dir.clear();
  }
  if (dir.empty()) return;
  std::error_code ignored;
  if (error.empty() || !wrote_artifacts) {
    fs::remove(dir / kIncompleteMarker, ignored);  // finished, or failed before writing anything
    return;
  }
  try {
    write_file_atomic(dir / kIncompleteMarker, marker_text(command, "it failed while writing: " + error));
  } catch (...) {
  }
}

}  // namespace coverpath::cli
