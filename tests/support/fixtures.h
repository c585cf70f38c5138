#pragma once
// Meshes generated in code for the tests: the project ships no mesh files.

#include "coverpath/core/tri_mesh.h"

#include <filesystem>
#include <string>

namespace coverpath::test {

// Axis-aligned cube [0, s]^3, 8 vertices, 12 outward-facing triangles.
TriMesh make_cube(double s = 1.0);
// Flat n x n grid of squares (2n² triangles) on [0, s]^2 at z = 0, normals +z.
TriMesh make_grid(int n, double s = 1.0);
// Icosphere of radius r: 20·4^subdivisions triangles, outward normals.
TriMesh make_icosphere(int subdivisions, double r = 1.0);
// Vertices and faces of `a` followed by `b` (two components).
TriMesh concatenate(const TriMesh& a, const TriMesh& b);

// Writers for every format the reader accepts (test-only, minimal).
void write_stl_binary(const std::filesystem::path& path, const TriMesh& mesh,
                      const std::string& header = "coverpath test");
void write_stl_ascii(const std::filesystem::path& path, const TriMesh& mesh);
void write_ply_ascii(const std::filesystem::path& path, const TriMesh& mesh);
void write_ply_binary(const std::filesystem::path& path, const TriMesh& mesh);
void write_obj(const std::filesystem::path& path, const TriMesh& mesh);
void write_off(const std::filesystem::path& path, const TriMesh& mesh);
void write_text(const std::filesystem::path& path, const std::string& text);
std::string read_text(const std::filesystem::path& path);

// A fresh, empty folder under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The shared mesh catalogue (COVERPATH_TEST_MESHES), or empty when unset.
std::filesystem::path catalogue_dir();
// Path of the coverpath executable under test.
std::filesystem::path cli_path();

}  // namespace coverpath::test
