#pragma once
//! \file input_file.h
//! The readers under fuzzing take paths, so each input is written to a file of
//! its own name first: in /dev/shm when there is one, named by the process so
//! that parallel fuzzing jobs never share it.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <unistd.h>

namespace coverpath::fuzz {

class InputFile {
 public:
  InputFile(const std::uint8_t* data, std::size_t size, const std::string& extension) {
    std::error_code ec;
    const std::filesystem::path shm = "/dev/shm";
    const std::filesystem::path dir =
        std::filesystem::is_directory(shm, ec) ? shm : std::filesystem::temp_directory_path();
    path_ = dir / ("coverpath-fuzz-" + std::to_string(::getpid()) + extension);
    std::FILE* out = std::fopen(path_.c_str(), "wb");
    if (out == nullptr) std::abort();  // the harness cannot run: not a finding of the reader
    if (size > 0 && std::fwrite(data, 1, size, out) != size) std::abort();
    if (std::fclose(out) != 0) std::abort();
  }
  ~InputFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

//! A property of the reader's contract broke: crash so the fuzzer keeps the input.
[[noreturn]] inline void broken(const char* what) {
  std::fprintf(stderr, "coverpath fuzz: contract broken: %s\n", what);
  std::abort();
}

}  // namespace coverpath::fuzz
