// A dense scan with defects, planned whole: memory and time per stage.
//
// Issue 16 names an 871k-face scan (151 components, 111 zero-area faces)
// that must plan in at most 4 GB. Its stand-in is built here from the shared
// igea.ply (268,686 faces, metres): each face cut into four (1,074,744
// faces), 150 separate 1 mm pieces beside it and 111 zero-area faces. Prints
// each stage's wall time, CPU time and the process's peak resident memory.
//
//   COVERPATH_TEST_MESHES=../shared/meshes build/benchmarks/bench_big_scan

#include "bench_support.h"

#include "coverpath/io/read_mesh.h"
#include "coverpath/pipeline.h"

#include <array>
#include <fstream>
#include <map>

namespace {

using namespace coverpath;

// The stand-in, written as binary PLY to `path`; returns its face count.
std::size_t write_big_scan(const TriMesh& m, const std::filesystem::path& path) {
  std::vector<Eigen::Vector3d> v;
  for (std::int32_t i = 0; i < m.num_vertices(); ++i) v.push_back(m.vertex(i));
  std::map<std::pair<int, int>, int> middle;
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    if (const auto it = middle.find(key); it != middle.end()) return it->second;
    v.push_back(0.5 * (v[a] + v[b]));
    return middle[key] = static_cast<int>(v.size()) - 1;
  };
  std::vector<std::array<int, 3>> f;
  for (std::int32_t k = 0; k < m.num_faces(); ++k) {
    const int a = m.faces()(k, 0), b = m.faces()(k, 1), c = m.faces()(k, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    f.push_back({a, ab, ca});
    f.push_back({ab, b, bc});
    f.push_back({ca, bc, c});
    f.push_back({ab, bc, ca});
  }
  const Eigen::Vector3d high = m.bounding_box().max();
  for (int p = 0; p < 150; ++p) {  // two triangles of 1 mm each, beside the part
    const Eigen::Vector3d at = high + Eigen::Vector3d(0.01 + 0.003 * (p % 10), 0.003 * (p / 10), 0.0);
    const int base = static_cast<int>(v.size());
    for (const Eigen::Vector3d& d : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1e-3, 0, 0), Eigen::Vector3d(0, 1e-3, 0),
                                     Eigen::Vector3d(1e-3, 1e-3, 0)}) {
      v.push_back(at + d);
    }
    f.push_back({base, base + 1, base + 2});
    f.push_back({base + 1, base + 3, base + 2});
  }
  for (int z = 0; z < 111; ++z) {  // zero-area faces: a corner repeated
    const std::array<int, 3> t = f[static_cast<std::size_t>(z) * 9973 % f.size()];
    f.push_back({t[0], t[1], t[1]});
  }
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << v.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << f.size()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Eigen::Vector3d& p : v) out.write(reinterpret_cast<const char*>(p.data()), 24);
  for (const std::array<int, 3>& t : f) {
    const unsigned char n = 3;
    out.write(reinterpret_cast<const char*>(&n), 1);
    out.write(reinterpret_cast<const char*>(t.data()), 12);
  }
  return f.size();
}

}  // namespace

int main() {
  const std::filesystem::path meshes = bench::mesh_dir_or_exit("bench_big_scan");
  const LoadedMesh igea = read_mesh(meshes / "igea.ply", {.units = Units::kMetres});
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "coverpath-bench-big-scan.ply";
  const std::size_t faces = write_big_scan(igea.mesh, file);
  std::printf("stand-in scan: igea cut 1-to-4 with 150 pieces and 111 zero-area faces: %zu faces\n", faces);
  PlanOptions options;
  options.read.units = Units::kMetres;
  const bench::Stopwatch watch;
  const PlanResult result = run_plan(file, options);
  const double total = watch.seconds();
  std::printf("%-20s %9s %9s %12s\n", "stage", "wall s", "cpu s", "peak RSS MB");
  double peak = 0.0;
  for (const StageTiming& t : result.timings) {
    std::printf("%-20s %9.2f %9.2f %12.0f\n", t.stage.c_str(), t.seconds, t.cpu_seconds, t.peak_rss_mb);
    peak = std::max(peak, t.peak_rss_mb);
  }
  std::printf("whole plan: %.1f s, peak resident memory %.0f MB (issue 16's limit: 4096 MB); %zu viewpoints, "
              "%d parts\n",
              total, peak, result.view ? result.view->viewpoints.size() : 0,
              result.segmentation ? result.segmentation->num_parts : 0);
  std::filesystem::remove(file);
  return peak <= 4096.0 ? 0 : 1;
}
