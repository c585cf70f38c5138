#include "cli.h"

#include <unistd.h>

#include <cstdio>

namespace coverpath::cli {

Progress::Progress(const GlobalFlags& flags) : enabled_(!flags.quiet && ::isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() { clear_line(); }

void Progress::clear_line() {
  if (drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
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
  }
  if (fraction >= 1.0) {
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
