#pragma once
// Meshes generated in code for the tests: the project ships no mesh files.

#include "coverpath/core/surface_point.h"
#include "coverpath/core/tri_mesh.h"

#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace coverpath::test {

// Axis-aligned cube [0, s]^3, 8 vertices, 12 outward-facing triangles.
TriMesh make_cube(double s = 1.0);
// Flat n x n grid of squares (2n² triangles) on [0, s]^2 at z = 0, normals +z.
TriMesh make_grid(int n, double s = 1.0);
// Flat nx x ny grid of cells (2 triangles each) on [0, sx] x [0, sy] at z = 0:
// cell (i, j) holds faces 2(j·nx + i) (corners (i,j), (i+1,j), (i+1,j+1)) and
// 2(j·nx + i) + 1 (corners (i,j), (i+1,j+1), (i,j+1)); normals +z.
TriMesh make_rect_grid(int nx, int ny, double sx, double sy);
// Icosphere of radius r: 20·4^subdivisions triangles, outward normals.
TriMesh make_icosphere(int subdivisions, double r = 1.0);
// A blind square hole 1 cm wide and 8 cm deep, its mouth at z = 8 cm: the
// bottom (faces 0, 1, facing up) and four walls (faces 2..9, facing into the
// hole); no rim.
TriMesh make_deep_hole();
// Vertices and faces of `a` followed by `b` (two components).
TriMesh concatenate(const TriMesh& a, const TriMesh& b);
// Defects as scans and exports carry them, injected into a clean mesh: a
// share of its faces repeated (corners turned), fins (a triangle standing on
// an edge, which then has three faces), and zero-area slivers hanging on an
// edge (its midpoint as a new vertex). None changes a geodesic distance
// between points of the clean faces.
struct Defects {
  double duplicates = 0.0, fins = 0.0, slivers = 0.0;  // shares of the clean faces
  std::uint64_t seed = 1;
};
struct DefectMesh {
  TriMesh mesh;                      // the clean faces first, in their order, then the defects
  std::vector<std::int32_t> origin;  // per face, the clean face it repeats or stands on
};
DefectMesh inject_defects(const TriMesh& clean, const Defects& defects);
// Whether p lies on face f: within 1e-9 of the mesh's diagonal off its
// plane, and every barycentric there at least -slack.
bool on_face(const TriMesh& mesh, std::int32_t f, const Eigen::Vector3d& p, double slack = 1e-9);
// A point on a face drawn uniformly, with uniform barycentrics there.
SurfacePoint random_point(const TriMesh& mesh, std::mt19937_64& rng);

// Writers for every format the reader accepts (test-only, minimal).
void write_stl_binary(const std::filesystem::path& path, const TriMesh& mesh,
                      const std::string& header = "coverpath test");
void write_stl_ascii(const std::filesystem::path& path, const TriMesh& mesh);
void write_ply_ascii(const std::filesystem::path& path, const TriMesh& mesh);
void write_ply_binary(const std::filesystem::path& path, const TriMesh& mesh);
void write_obj(const std::filesystem::path& path, const TriMesh& mesh);
void write_off(const std::filesystem::path& path, const TriMesh& mesh);
// 3MF through Assimp's own exporter (single precision, as 3MF holds).
void write_3mf(const std::filesystem::path& path, const TriMesh& mesh);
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

// The shared mesh catalogue (COVERPATH_TEST_MESHES), or empty when unset;
// with CI set, an unset or missing catalogue fails the calling test.
std::filesystem::path catalogue_dir();
// Why a catalogue test skips, and what to run instead.
inline constexpr const char* kNoCatalogue =
    "COVERPATH_TEST_MESHES is not set: run `COVERPATH_TEST_MESHES=../shared/meshes make test` for the mesh "
    "catalogue tests";
// The mesh files of a catalogue folder (every format the reader takes), sorted.
std::vector<std::filesystem::path> catalogue_meshes(const std::filesystem::path& dir);
// Path of the coverpath executable under test.
std::filesystem::path cli_path();

// One run of the coverpath executable: `prefix coverpath args`, through the
// shell, with stdin from /dev/null; its exit code (128 + the signal when
// killed) and what it printed.
struct CliRun {
  int code = -1;
  std::string out, err;
};
CliRun run_cli(const std::string& args, const TempDir& dir, const std::string& prefix = "");

}  // namespace coverpath::test
