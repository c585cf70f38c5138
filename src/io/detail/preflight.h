#pragma once
// Cheap checks on a file's header before a library parses it, so that a lie in
// the header (a count the file cannot hold) or an obviously wrong file gets a
// precise message instead of an allocation storm or a generic parse failure.
// Each throws InputError naming the path; none parses the mesh itself.

#include <cstdint>
#include <filesystem>

namespace coverpath::detail {

// Decides binary vs ASCII STL from the size the binary header implies (a
// binary STL may well start with "solid"); throws for truncated files.
bool preflight_stl(const std::filesystem::path& path, std::uintmax_t file_bytes);
// Checks the PLY magic, the header's end and that element counts fit the file.
void preflight_ply(const std::filesystem::path& path, std::uintmax_t file_bytes);
// Checks the OFF counts fit the file (CGAL allocates them up front).
void preflight_off(const std::filesystem::path& path, std::uintmax_t file_bytes);
// Reads every part of a 3MF's zip once, checking its checksum and the
// inflated size (Assimp aborts on a bad checksum).
void preflight_3mf(const std::filesystem::path& path);
// Checks that a text format (OBJ) is text.
void preflight_text(const std::filesystem::path& path);

}  // namespace coverpath::detail
