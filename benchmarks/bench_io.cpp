// Mesh input: parse + TriMesh + defect report on catalogue meshes.
// Needs COVERPATH_TEST_MESHES (make bench sets it to ../shared/meshes).
// Target (issue 2): igea.ply, 268,686 faces, load plus full report < 1 s.
#include "coverpath/io/read_mesh.h"
#include "io/detail/polygon_soup.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace {

namespace fs = std::filesystem;

fs::path mesh_path(const char* name) {
  const char* dir = std::getenv("COVERPATH_TEST_MESHES");
  return dir == nullptr ? fs::path() : fs::path(dir) / name;
}

void read_and_report(benchmark::State& state, const char* name) {
  const fs::path path = mesh_path(name);
  if (path.empty() || !fs::exists(path)) {
    state.SkipWithError("set COVERPATH_TEST_MESHES to the shared mesh folder");
    return;
  }
  std::int64_t faces = 0;
  for (auto _ : state) {
    const coverpath::LoadedMesh loaded = coverpath::read_mesh(path);
    faces = loaded.mesh.num_faces();
    benchmark::DoNotOptimize(loaded.report.num_components);
  }
  state.counters["faces"] = static_cast<double>(faces);
  state.counters["faces_per_s"] = benchmark::Counter(static_cast<double>(faces), benchmark::Counter::kIsIterationInvariantRate);
}

void analyze_only(benchmark::State& state, const char* name) {
  const fs::path path = mesh_path(name);
  if (path.empty() || !fs::exists(path)) {
    state.SkipWithError("set COVERPATH_TEST_MESHES to the shared mesh folder");
    return;
  }
  const coverpath::LoadedMesh loaded = coverpath::read_mesh(path);
  for (auto _ : state) benchmark::DoNotOptimize(coverpath::analyze_mesh(loaded.mesh).num_boundary_loops);
  state.counters["faces"] = loaded.mesh.num_faces();
}

void build_tri_mesh(benchmark::State& state, const char* name) {
  const fs::path path = mesh_path(name);
  if (path.empty() || !fs::exists(path)) {
    state.SkipWithError("set COVERPATH_TEST_MESHES to the shared mesh folder");
    return;
  }
  const coverpath::LoadedMesh loaded = coverpath::read_mesh(path);
  for (auto _ : state) {
    coverpath::TriMesh mesh(loaded.mesh.vertices(), loaded.mesh.faces());
    benchmark::DoNotOptimize(mesh.num_edges());
  }
  state.counters["faces"] = loaded.mesh.num_faces();
}

// igea written once as ASCII OFF (17 significant digits), in the temp folder.
fs::path igea_off() {
  static const fs::path path = [] {
    const fs::path ply = mesh_path("igea.ply");
    if (ply.empty() || !fs::exists(ply)) return fs::path();
    const coverpath::LoadedMesh loaded = coverpath::read_mesh(ply);
    const fs::path off = fs::temp_directory_path() / "coverpath-bench-igea.off";
    std::ofstream out(off);
    out.precision(17);
    out << "OFF\n" << loaded.mesh.num_vertices() << ' ' << loaded.mesh.num_faces() << " 0\n";
    const auto& V = loaded.mesh.vertices();
    const auto& F = loaded.mesh.faces();
    for (Eigen::Index v = 0; v < V.rows(); ++v) out << V(v, 0) << ' ' << V(v, 1) << ' ' << V(v, 2) << '\n';
    for (Eigen::Index f = 0; f < F.rows(); ++f) out << "3 " << F(f, 0) << ' ' << F(f, 1) << ' ' << F(f, 2) << '\n';
    return off;
  }();
  return path;
}

// Parsing only: CGAL's read_OFF (the former reader, now the test oracle)
// beside coverpath's own.
void parse_off(benchmark::State& state, bool cgal) {
  const fs::path path = igea_off();
  if (path.empty()) {
    state.SkipWithError("set COVERPATH_TEST_MESHES to the shared mesh folder");
    return;
  }
  std::size_t faces = 0;
  for (auto _ : state) {
    coverpath::detail::PolygonSoup soup;
    if (cgal) {
      coverpath::detail::read_off_cgal(path, soup);
    } else {
      coverpath::detail::read_off(path, fs::file_size(path), soup);
    }
    faces = soup.polygons.size();
  }
  state.counters["faces"] = static_cast<double>(faces);
  state.counters["MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}

}  // namespace

BENCHMARK_CAPTURE(parse_off, igea_off_cgal_read_OFF, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(parse_off, igea_off_coverpath, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(read_and_report, igea_ply, "igea.ply")->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK_CAPTURE(read_and_report, bun_zipper_ply, "bun_zipper.ply")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(read_and_report, bunny_binary_stl, "bunny_binary.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(read_and_report, prusa_extruder_body_stl, "prusa_extruder_body.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(build_tri_mesh, igea_ply, "igea.ply")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(analyze_only, igea_ply, "igea.ply")->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
