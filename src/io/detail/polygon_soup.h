#pragma once
// What a format reader hands back before it becomes a TriMesh: the file's own
// points and polygons, indices as the file gave them (0-based).

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace coverpath::detail {

struct PolygonSoup {
  std::vector<std::array<double, 3>> points;
  std::vector<std::vector<std::int64_t>> polygons;
  std::string reader;              // library and version that parsed it
  std::vector<std::string> notes;  // facts worth telling the user
  std::vector<std::string> library_messages;  // what the parser said about a rejection
};

// CGAL 5.5 polygon-soup readers. `stl_binary` selects the STL flavour, which the
// caller has decided from the file size (CGAL's own sniffing trusts "solid").
// Return false when the library rejects the file.
bool read_ply_cgal(const std::filesystem::path& path, PolygonSoup& soup);
bool read_off_cgal(const std::filesystem::path& path, PolygonSoup& soup);
bool read_obj_cgal(const std::filesystem::path& path, PolygonSoup& soup);
bool read_stl_cgal(const std::filesystem::path& path, bool stl_binary, PolygonSoup& soup);

// ASCII OFF, read by coverpath's own parser (off_reader.cpp); throws
// InputError naming the line for anything it cannot read. read_off_cgal is
// kept as its test oracle.
void read_off(const std::filesystem::path& path, std::uintmax_t file_bytes, PolygonSoup& soup);

// Assimp, for 3MF and any other format it knows. On failure returns false and
// puts Assimp's message into `error`.
bool read_assimp(const std::filesystem::path& path, PolygonSoup& soup, std::string& error);
// True when Assimp has an importer for the file's extension.
bool assimp_supports(const std::filesystem::path& path);

}  // namespace coverpath::detail
