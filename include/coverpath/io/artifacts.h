#pragma once
//! \file artifacts.h
//! Writing a run's outputs: an output folder that is never half-written over,
//! and files that appear whole or not at all.

#include <filesystem>
#include <mutex>
#include <string>
#include <string_view>

namespace coverpath {

//! Writes `bytes` to `path` atomically: a temporary file in the same folder,
//! flushed and fsync'ed, then renamed over `path`. Readers see the old file or
//! the new one, never a part. Throws OutputError (kOutputFailed) naming the path.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

//! Held by write_file_atomic from creating its temporary file to renaming
//! it: whoever holds it knows that no artifact is half-written (the CLI's
//! stop on SIGINT or SIGTERM takes it before ending the process).
std::recursive_mutex& artifact_write_lock();

//! Makes `dir` ready to receive a run's artifacts: creates it (and parents) if
//! missing; refuses a non-empty folder unless `force` (OutputError, kOutputExists),
//! and refuses a path that exists but is not a folder.
void prepare_output_dir(const std::filesystem::path& dir, bool force);

}  // namespace coverpath
