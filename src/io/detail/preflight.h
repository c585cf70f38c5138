#pragma once
// Cheap checks on a file's header before a library parses it, so that a lie in
// the header (a count the file cannot hold) or an obviously wrong file gets a
// precise message instead of an allocation storm or a generic parse failure.
// Each throws InputError naming the path; none parses the mesh itself.

#include "coverpath/core/exceptions.h"

#include <cstdint>
#include <filesystem>
#include <string>

namespace coverpath::detail {

// Throws InputError(kind) with "<path>: <problem>".
[[noreturn]] void fail(ErrorKind kind, const std::filesystem::path& path, const std::string& problem);
// A header's claim of `what` needing `needed` bytes in a file of `have`:
// "truncated" when close, a size-limit error when far beyond the file.
[[noreturn]] void fail_claim(const std::filesystem::path& path, const std::string& what, long double needed,
                             std::uintmax_t have);
// A count as the file wrote it, exact up to 1e18, else in scientific notation.
std::string count_text(long double count);

// Decides binary vs ASCII STL from the size the binary header implies (a
// binary STL may well start with "solid"); throws for truncated files.
bool preflight_stl(const std::filesystem::path& path, std::uintmax_t file_bytes);
// Checks the PLY magic, the header's end and that element counts fit the file.
void preflight_ply(const std::filesystem::path& path, std::uintmax_t file_bytes);
// Reads every part of a 3MF's zip once, checking its checksum and the
// inflated size (Assimp aborts on a bad checksum).
void preflight_3mf(const std::filesystem::path& path);
// Checks that a text format (OBJ) is text.
void preflight_text(const std::filesystem::path& path);

}  // namespace coverpath::detail
