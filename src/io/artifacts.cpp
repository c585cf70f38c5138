#include "coverpath/io/artifacts.h"

#include "coverpath/core/exceptions.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>

namespace coverpath {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail(ErrorKind kind, const fs::path& path, const std::string& problem) {
  throw OutputError(kind, path.string() + ": " + problem);
}

}  // namespace

std::recursive_mutex& artifact_write_lock() {
  static std::recursive_mutex lock;
  return lock;
}

void write_file_atomic(const fs::path& path, std::string_view bytes) {
  const std::lock_guard<std::recursive_mutex> hold(artifact_write_lock());
  static std::atomic<unsigned> counter{0};
  const fs::path tmp = path.parent_path() /
                       ("." + path.filename().string() + ".tmp." + std::to_string(::getpid()) + "." +
                        std::to_string(counter++));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(ErrorKind::kOutputFailed, path, std::string("cannot create: ") + std::strerror(errno));
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      fail(ErrorKind::kOutputFailed, path, "write failed: " + why + " (disk full?)");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    fail(ErrorKind::kOutputFailed, path, "could not be flushed to disk: " + why);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    fail(ErrorKind::kOutputFailed, path, "could not be put in place: " + why);
  }
}

void prepare_output_dir(const fs::path& dir, bool force) {
  std::error_code ec;
  const auto status = fs::status(dir, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) {
      fail(ErrorKind::kOutputFailed, dir, "exists and is not a folder; choose another output path");
    }
    if (!force && !fs::is_empty(dir, ec)) {
      fail(ErrorKind::kOutputExists, dir,
           "is not empty; pass --force to write into it (files of the same name are replaced)");
    }
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) fail(ErrorKind::kOutputFailed, dir, "cannot create the output folder: " + ec.message());
}

}  // namespace coverpath
