// CCVT segmentation speed and quality on catalogue meshes, next to CGAL's
// Variational_shape_approximation (L21, the same mesh and m) as a reference.
// Needs COVERPATH_TEST_MESHES. Targets (issue 3): <= 20 ms per Lloyd iteration
// at ~85k faces; the whole Bunny (m = 364) in <= 0.5 s.
#include "coverpath/io/read_mesh.h"
#include "coverpath/segment/ccvt.h"
#include "bench_support.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Variational_shape_approximation.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

namespace fs = std::filesystem;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

SurfaceMesh to_surface_mesh(const coverpath::TriMesh& mesh) {
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> v(static_cast<std::size_t>(mesh.num_vertices()));
  for (std::int32_t i = 0; i < mesh.num_vertices(); ++i) {
    v[i] = sm.add_vertex(Kernel::Point_3(mesh.vertices()(i, 0), mesh.vertices()(i, 1), mesh.vertices()(i, 2)));
  }
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    sm.add_face(v[mesh.faces()(f, 0)], v[mesh.faces()(f, 1)], v[mesh.faces()(f, 2)]);
  }
  return sm;
}

// Milliseconds per VSA iteration (partition + fit), seeding excluded.
double vsa_ms_per_iteration(const coverpath::TriMesh& mesh, std::int32_t m, int iterations) {
  SurfaceMesh sm = to_surface_mesh(mesh);
  using Metric = CGAL::Surface_mesh_approximation::L21_metric_plane_proxy<SurfaceMesh>;
  using Vsa = CGAL::Variational_shape_approximation<SurfaceMesh, decltype(get(CGAL::vertex_point, sm)), Metric>;
  Metric metric(sm, get(CGAL::vertex_point, sm));
  Vsa vsa(sm, get(CGAL::vertex_point, sm), metric);
  vsa.initialize_seeds(CGAL::parameters::seeding_method(CGAL::Surface_mesh_approximation::RANDOM)
                           .max_number_of_proxies(static_cast<std::size_t>(m))
                           .number_of_relaxations(0));
  const coverpath::bench::Stopwatch watch;
  vsa.run(static_cast<std::size_t>(iterations));
  return watch.ms() / iterations;
}

struct Row {
  const char* mesh;
  std::int32_t clusters;  // 0: from the default nozzle
};

}  // namespace

int main() {
  const fs::path dir = coverpath::bench::mesh_dir_or_exit("bench_segment");
  const Row rows[] = {{"armadillo.ply", 300}, {"bun_zipper.ply", 0}, {"igea.ply", 0}};
  std::printf("%-16s %8s %6s %5s %9s %9s %9s %8s %8s %11s %7s\n", "mesh", "faces", "m", "iter", "ms/iter", "total_ms",
              "evals/f/i", "RSD%", "Funr%", "vsa_ms/iter", "vsa/us");
  for (const Row& row : rows) {
    const fs::path path = dir / row.mesh;
    if (!fs::exists(path)) continue;
    const coverpath::LoadedMesh loaded = coverpath::read_mesh(path);
    const auto& mesh = loaded.mesh;
    coverpath::CcvtOptions options;
    options.num_clusters = row.clusters;
    const coverpath::bench::Stopwatch watch;
    const coverpath::Segmentation seg = coverpath::segment_ccvt(mesh, options);
    const double total = watch.ms();
    const double per_iteration = 1000.0 * seg.seconds_lloyd / seg.iterations;
    const auto m = static_cast<std::int32_t>(seg.clusters.size());
    const double vsa = vsa_ms_per_iteration(mesh, m, 5);
    std::printf("%-16s %8d %6d %5d %9.2f %9.1f %9.2f %8.2f %8.2f %11.1f %7.1f\n", row.mesh, mesh.num_faces(), m,
                seg.iterations, per_iteration, total,
                static_cast<double>(seg.cost_evaluations) / mesh.num_faces() / seg.iterations, seg.metrics.rsd_pct,
                seg.metrics.f_unreach_pct, vsa, vsa / per_iteration);
  }

  // Quality of the paper's energy against plain CVT on the Bunny (m = 364).
  const fs::path bunny = dir / "bun_zipper.ply";
  if (fs::exists(bunny)) {
    const coverpath::LoadedMesh loaded = coverpath::read_mesh(bunny);
    std::printf("\nBunny, m from the nozzle: metric, iterations, RSD %%, F_unreach %% (faces), F_unreach %% (area), final E\n");
    for (const auto metric : {coverpath::CcvtMetric::kL1n, coverpath::CcvtMetric::kL2n, coverpath::CcvtMetric::kL1,
                              coverpath::CcvtMetric::kL2}) {
      const auto seg = coverpath::segment_ccvt(loaded.mesh, {.metric = metric});
      std::printf("  %-4s %4d %7.2f %7.2f %7.2f %.6g\n", coverpath::to_string(metric), seg.iterations,
                  seg.metrics.rsd_pct, seg.metrics.f_unreach_pct, seg.metrics.f_unreach_area_pct,
                  seg.energy_history.back());
    }
    std::printf("\nBunny l1n, init: final E over seeds 1-3\n");
    for (const auto init : {coverpath::CcvtInit::kKMeansPlusPlus, coverpath::CcvtInit::kRandom}) {
      std::printf("  %-8s", coverpath::to_string(init));
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        std::printf(" %.6g", coverpath::segment_ccvt(loaded.mesh, {.init = init, .seed = seed}).energy_history.back());
      }
      std::printf("\n");
    }
  }
  return 0;
}
