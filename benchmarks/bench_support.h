#pragma once
// What the benchmark programs share: the mesh catalogue and a stopwatch.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace coverpath::bench {

// The shared mesh folder from COVERPATH_TEST_MESHES; exits with a message when unset.
inline std::filesystem::path mesh_dir_or_exit(const char* program) {
  const char* dir = std::getenv("COVERPATH_TEST_MESHES");
  if (dir == nullptr) {
    std::fprintf(stderr, "%s: set COVERPATH_TEST_MESHES to the shared mesh folder\n", program);
    std::exit(1);
  }
  return dir;
}

class Stopwatch {
 public:
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  double ms() const { return 1000.0 * seconds(); }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace coverpath::bench
