#include "cli.h"

#include <unistd.h>

#include <cstdio>

namespace coverpath::cli {

Progress::Progress(const GlobalFlags& flags) : enabled_(!flags.quiet), terminal_(::isatty(STDERR_FILENO) == 1) {
  if (enabled_ && !terminal_) ticker_ = std::thread([this] { tick(); });
}

Progress::~Progress() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (ticker_.joinable()) ticker_.join();
  clear_line();
}

void Progress::clear_line() {
  if (drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
  }
}

// Without a terminal (a log file, a pipe, a batch system): a line every 5 s
// once a stage has run for 2 s, whether or not the stage reports fractions,
// so a log shows where a long job is.
void Progress::tick() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!wake_.wait_for(lock, std::chrono::milliseconds(250), [this] { return stopping_; })) {
    const auto now = std::chrono::steady_clock::now();
    if (stage_.empty() || finished_ || now - stage_start_ < std::chrono::seconds(2)) continue;
    if (lines_ > 0 && now - last_line_ < std::chrono::seconds(5)) continue;
    last_line_ = now;
    ++lines_;
    std::fprintf(stderr, "coverpath: %s %d %% (%.0f s)\n", stage_.c_str(), static_cast<int>(fraction_ * 100),
                 std::chrono::duration<double>(now - stage_start_).count());
    std::fflush(stderr);
  }
}

void Progress::update(std::string_view stage, double fraction) {
  if (!enabled_) return;
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (stage != stage_) {
    clear_line();
    stage_ = stage;
    stage_start_ = now;
    lines_ = 0;
  }
  fraction_ = fraction;
  finished_ = fraction >= 1.0;
  if (!terminal_) return;  // the ticker writes
  if (finished_) {
    clear_line();
    return;
  }
  if (now - stage_start_ < std::chrono::seconds(1)) return;
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  std::fprintf(stderr, "\r\033[K%-16.*s [%.*s%*s] %3d%%", static_cast<int>(stage_.size()), stage_.data(), filled,
               "##############################", kWidth - filled, "", static_cast<int>(fraction * 100));
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace coverpath::cli
