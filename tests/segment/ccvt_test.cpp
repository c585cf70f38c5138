#include "coverpath/segment/ccvt.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/segment/segmentation_io.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

// The invariants every segmentation must satisfy, whatever the mesh.
void expect_valid(const TriMesh& mesh, const Segmentation& seg, std::int32_t expected_m) {
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  ASSERT_EQ(m, expected_m);
  ASSERT_EQ(seg.face_cluster.size(), static_cast<std::size_t>(mesh.num_faces()));
  std::vector<std::int32_t> count(m, 0);
  std::vector<double> area(m, 0.0);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    const std::int32_t c = seg.face_cluster[f];
    ASSERT_GE(c, 0);
    ASSERT_LT(c, m);
    ++count[c];
    area[c] += mesh.face_areas()[f];
  }
  double total = 0.0;
  for (std::int32_t c = 0; c < m; ++c) {
    const Cluster& cl = seg.clusters[c];
    EXPECT_EQ(cl.id, c);
    EXPECT_GT(count[c], 0) << "cluster " << c << " is empty";
    EXPECT_EQ(cl.num_faces, count[c]);
    EXPECT_NEAR(cl.area_m2, area[c], 1e-12 * mesh.total_area());
    EXPECT_NEAR(cl.normal.norm(), 1.0, 1e-9);
    ASSERT_GE(cl.generator_face, 0);
    EXPECT_EQ(seg.face_cluster[cl.generator_face], c) << "generator lies on another cluster's face";
    EXPECT_NEAR(cl.generator_barycentric.sum(), 1.0, 1e-9);
    EXPECT_GE(cl.generator_barycentric.minCoeff(), -1e-9);
    total += cl.area_m2;
  }
  EXPECT_NEAR(total, mesh.total_area(), 1e-9 * mesh.total_area());

  // Every cluster is one edge-connected piece.
  std::vector<char> seen(static_cast<std::size_t>(mesh.num_faces()), 0);
  for (std::int32_t c = 0; c < m; ++c) {
    std::vector<std::int32_t> queue{seg.clusters[c].generator_face};
    seen[queue[0]] = 1;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::int32_t f = queue[q];
      for (int k = 0; k < 3; ++k) {
        for (const std::int32_t g : mesh.edge_faces().row(mesh.face_edges()(f, k))) {
          if (seg.face_cluster[g] == c && !seen[g]) {
            seen[g] = 1;
            queue.push_back(g);
          }
        }
      }
    }
    EXPECT_EQ(static_cast<std::int32_t>(queue.size()), count[c]) << "cluster " << c << " is not connected";
  }

  // Neighbour lists: symmetric, and exactly the clusters sharing an edge.
  std::vector<std::set<std::int32_t>> adjacent(m);
  for (std::int32_t e = 0; e < mesh.num_edges(); ++e) {
    const auto faces = mesh.edge_faces().row(e);
    for (std::size_t i = 0; i < faces.size(); ++i)
      for (std::size_t j = 0; j < faces.size(); ++j) {
        const auto a = seg.face_cluster[faces[i]], b = seg.face_cluster[faces[j]];
        if (a != b) adjacent[a].insert(b);
      }
  }
  for (std::int32_t c = 0; c < m; ++c) {
    EXPECT_EQ(std::vector<std::int32_t>(adjacent[c].begin(), adjacent[c].end()), seg.clusters[c].neighbors);
  }
  // docs/segment.md: the assignment returned is the one with the lowest E seen.
  ASSERT_FALSE(seg.energy_history.empty());
  EXPECT_EQ(seg.energy, *std::min_element(seg.energy_history.begin(), seg.energy_history.end()));
  ASSERT_GE(seg.best_iteration, 0);
  ASSERT_LT(seg.best_iteration, static_cast<std::int32_t>(seg.energy_history.size()));
  EXPECT_EQ(seg.energy, seg.energy_history[seg.best_iteration]);
}

TEST(Ccvt, PartitionsAnIcosphere) {
  const TriMesh sphere = test::make_icosphere(4, 0.05);
  const Segmentation seg = segment_ccvt(sphere, {.num_clusters = 60});
  expect_valid(sphere, seg, 60);
  EXPECT_LT(seg.energy_history.back(), seg.energy_history.front());
}

TEST(Ccvt, NozzleRadiusGivesTheClusterCount) {
  EXPECT_EQ(clusters_for_nozzle(M_PI * 1e-4 * 300, 1e-2), 300);
  const TriMesh sphere = test::make_icosphere(4, 0.05);
  const Segmentation seg = segment_ccvt(sphere);  // default r_c = 5·√2 mm
  const auto m = clusters_for_nozzle(sphere.total_area(), 0.005 * std::sqrt(2.0));
  EXPECT_EQ(seg.num_clusters_requested, m);
  expect_valid(sphere, seg, m);
}

TEST(Ccvt, SphereClustersHaveNearlyEqualArea) {
  const TriMesh sphere = test::make_icosphere(6, 0.05);  // 81,920 faces, m = 200
  const Segmentation seg = segment_ccvt(sphere, {.metric = CcvtMetric::kL2});
  expect_valid(sphere, seg, 200);
  // A converged CVT on the sphere has cells of 5 and 6 sides whose areas
  // differ by a few percent (measured: 6.3 % at the default tolerance), and
  // no CVT of 200 cells on an icosphere is exactly equal: RSD is bounded on
  // both sides.
  EXPECT_LT(seg.metrics.rsd_pct, 7.0);
  EXPECT_GT(seg.metrics.rsd_pct, 0.5);
  const Segmentation l1n = segment_ccvt(sphere);
  EXPECT_LT(l1n.metrics.rsd_pct, 7.0);
  EXPECT_GT(l1n.metrics.rsd_pct, 0.5);
  // RSD is the SD of the cluster areas in units of σe (the paper's §III-A),
  // recomputed here from the clusters' own faces.
  std::vector<double> area(l1n.clusters.size(), 0.0);
  for (std::int32_t f = 0; f < sphere.num_faces(); ++f) area[l1n.face_cluster[f]] += sphere.face_areas()[f];
  double mean = 0.0, var = 0.0;
  for (const double a : area) mean += a / static_cast<double>(area.size());
  for (const double a : area) var += (a - mean) * (a - mean) / static_cast<double>(area.size());
  EXPECT_NEAR(l1n.metrics.area_sd_m2, std::sqrt(var), 1e-9 * std::sqrt(var));
  EXPECT_NEAR(l1n.metrics.rsd_pct, 100.0 * std::sqrt(var) / (M_PI * 5e-5), 1e-6);
  EXPECT_NEAR(l1n.metrics.sigma_e_m2, M_PI * 5e-5, 1e-12);
  EXPECT_EQ(l1n.metrics.f_unreach_faces, 0);
}

// RSD and F_unreach of a partition small enough to work out by hand: a 4 × 4
// grid of 1 cm cells (32 faces of 0.5 cm²) split 2 / 6 / 8 / 16 faces.
TEST(Ccvt, MetricsOfAHandMadePartition) {
  const TriMesh grid = test::make_grid(4, 0.04);
  std::vector<std::int32_t> label(32);
  for (std::int32_t f = 0; f < 32; ++f) label[f] = f < 2 ? 0 : f < 8 ? 1 : f < 16 ? 2 : 3;
  std::vector<Cluster> clusters(4);
  for (std::int32_t f = 0; f < 32; ++f) clusters[label[f]].area_m2 += grid.face_areas()[f];
  // Normals 0°, 30°, 59° and 61° off the faces' +z: only the last cluster's
  // 16 faces lie beyond θ0 = 60°.
  const double tilt_deg[4] = {0.0, 30.0, 59.0, 61.0};
  for (int c = 0; c < 4; ++c) {
    const double t = tilt_deg[c] * M_PI / 180.0;
    clusters[c].id = c;
    clusters[c].normal = Eigen::Vector3d(std::sin(t), 0.0, std::cos(t));
  }
  const double sigma_e = M_PI * 5e-5;  // r_c = 5·√2 mm
  const SegmentationMetrics r = segmentation_metrics(grid, label, clusters, sigma_e, M_PI / 3);
  // Areas 1, 3, 4, 8 cm²: mean 4, squared deviations 9, 1, 0, 16, variance 6.5.
  EXPECT_NEAR(r.area_sd_m2, std::sqrt(6.5) * 1e-4, 1e-15);
  EXPECT_NEAR(r.rsd_pct, 100.0 * std::sqrt(6.5) * 1e-4 / sigma_e, 1e-9);
  EXPECT_GT(r.rsd_pct, 150.0);
  EXPECT_LT(r.rsd_pct, 170.0);
  EXPECT_EQ(r.sigma_e_m2, sigma_e);
  EXPECT_EQ(r.f_unreach_faces, 16);
  EXPECT_DOUBLE_EQ(r.f_unreach_pct, 50.0);
  EXPECT_NEAR(r.f_unreach_area_pct, 50.0, 1e-9);
  // Equal clusters: no spread at all.
  for (auto& c : clusters) c.area_m2 = 4e-4;
  EXPECT_NEAR(segmentation_metrics(grid, label, clusters, sigma_e, M_PI / 3).rsd_pct, 0.0, 1e-9);
}

TEST(Ccvt, EveryMetricAndInitGivesAValidPartition) {
  const TriMesh cube = test::concatenate(test::make_icosphere(3, 0.03), test::make_cube(0.02));
  for (const auto metric : {CcvtMetric::kL1n, CcvtMetric::kL2n, CcvtMetric::kL1, CcvtMetric::kL2}) {
    for (const auto init : {CcvtInit::kKMeansPlusPlus, CcvtInit::kRandom}) {
      SCOPED_TRACE(std::string(to_string(metric)) + " " + to_string(init));
      const Segmentation seg = segment_ccvt(cube, {.num_clusters = 24, .metric = metric, .init = init});
      expect_valid(cube, seg, 24);
      EXPECT_EQ(seg.num_parts, 2);
      // The cube (a second part) gets its own clusters.
      std::set<std::int32_t> parts;
      for (const auto& c : seg.clusters) parts.insert(c.part);
      EXPECT_EQ(parts.size(), 2u);
    }
  }
}

TEST(Ccvt, MorePartsThanClustersGivesOneClusterPerPart) {
  TriMesh mesh = test::make_cube(0.01);
  for (int i = 0; i < 4; ++i) {
    TriMesh shifted(mesh.vertices().rowwise() + Eigen::RowVector3d(0.05 * (i + 1), 0, 0), test::make_cube(0.01).faces());
    mesh = test::concatenate(mesh, shifted);
  }
  const Segmentation seg = segment_ccvt(mesh, {.num_clusters = 2});
  EXPECT_EQ(seg.num_parts, 5);
  expect_valid(mesh, seg, 5);
}

TEST(Ccvt, OneClusterPerFace) {
  const TriMesh cube = test::make_cube();
  const Segmentation seg = segment_ccvt(cube, {.num_clusters = 12});
  expect_valid(cube, seg, 12);
}

TEST(Ccvt, SameSeedSameLabelsWithOneAndTwoThreads) {
  const TriMesh sphere = test::make_icosphere(5, 0.05);
  Segmentation one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = segment_ccvt(sphere, {.num_clusters = 120, .seed = 7});
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = segment_ccvt(sphere, {.num_clusters = 120, .seed = 7});
  }
  EXPECT_EQ(one.face_cluster, two.face_cluster);
  EXPECT_EQ(one.energy_history, two.energy_history);
  const Segmentation other = segment_ccvt(sphere, {.num_clusters = 120, .seed = 8});
  EXPECT_NE(one.face_cluster, other.face_cluster);
}

TEST(Ccvt, PrunedAssignmentEqualsNaive) {
  std::mt19937_64 rng(3);
  const TriMesh meshes[] = {test::make_icosphere(4, 0.05), test::make_grid(40, 0.1),
                            test::concatenate(test::make_icosphere(3, 0.02), test::make_cube(0.03))};
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const TriMesh& mesh : meshes) {
    std::int32_t num_parts = 0;
    const auto part = edge_connected_parts(mesh, &num_parts);
    for (const auto metric : {CcvtMetric::kL1n, CcvtMetric::kL2n, CcvtMetric::kL1, CcvtMetric::kL2}) {
      for (const int m : {1, 7, 90}) {
        // Random generators on random faces with random unit normals.
        GeneratorSet g;
        g.points.resize(m, 3);
        g.normals.resize(m, 3);
        for (int i = 0; i < m; ++i) {
          const std::int32_t f = static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(mesh.num_faces()));
          g.points.row(i) = mesh.centroid(f).transpose();
          g.normals.row(i) = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized().transpose();
          g.part.push_back(part[f]);
        }
        // Every part needs a generator: give missing parts one each.
        for (std::int32_t p = 0; p < num_parts; ++p) {
          if (std::find(g.part.begin(), g.part.end(), p) != g.part.end()) continue;
          const auto f = static_cast<std::int32_t>(std::find(part.begin(), part.end(), p) - part.begin());
          g.points.conservativeResize(g.points.rows() + 1, 3);
          g.normals.conservativeResize(g.normals.rows() + 1, 3);
          g.points.row(g.points.rows() - 1) = mesh.centroid(f).transpose();
          g.normals.row(g.normals.rows() - 1) = mesh.normal(f).transpose();
          g.part.push_back(p);
        }
        const auto mm = static_cast<std::int32_t>(g.part.size());
        std::vector<std::int32_t> hint(static_cast<std::size_t>(mesh.num_faces()));
        for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
          do {
            hint[f] = static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(mm));
          } while (g.part[hint[f]] != part[f]);
        }
        const CcvtEnergy energy{metric, mesh.diagonal() / 6, 0.93, 1 / 1.9, 7};
        const Assignment naive = assign_faces(mesh, part, g, energy, {}, false);
        const Assignment pruned = assign_faces(mesh, part, g, energy, hint, true);
        EXPECT_EQ(naive.label, pruned.label) << to_string(metric) << " m=" << m;
        EXPECT_DOUBLE_EQ(naive.energy, pruned.energy);
        // Warm-started from the answer, as in Lloyd's later iterations, the
        // pruned search does far less work for the same labels.
        const Assignment warm = assign_faces(mesh, part, g, energy, naive.label, true);
        EXPECT_EQ(warm.label, naive.label);
        if (m == 90) {
          EXPECT_LT(warm.evaluations, naive.evaluations);
        }
      }
    }
  }
}

TEST(Ccvt, EnergyIsTheEquation) {
  const CcvtEnergy e{CcvtMetric::kL1n, 0.5, 0.9, 0.5, 7.0};
  const Eigen::Vector3d c(0.1, 0.2, 0.3), n = Eigen::Vector3d::UnitZ(), z(0.0, 0.0, 0.0);
  // Aligned normals: only the distance term, (α2/α1)·‖c − z‖₁.
  EXPECT_NEAR(e.cost(c, n, z, n), 0.9 / 0.5 * 0.6, 1e-15);
  // Opposite normals: dot = -1 ≤ α3, so β = α4 and Υ = α4·(1 − (−1))/2 = α4.
  EXPECT_NEAR(e.cost(c, n, z, -n), 0.9 / 0.5 * 0.6 + 0.1 * 7.0, 1e-15);
  // Just above the threshold: β = 1.
  const Eigen::Vector3d tilted(std::sqrt(1 - 0.6 * 0.6), 0, 0.6);
  EXPECT_NEAR(e.cost(c, n, z, tilted), 0.9 / 0.5 * 0.6 + 0.1 * 1.0 * (1 - 0.6) / 2, 1e-15);
  const CcvtEnergy l2{CcvtMetric::kL2};
  EXPECT_NEAR(l2.cost(c, n, z, -n), c.norm(), 1e-15);
  EXPECT_NEAR(l2.energy(2.0, 3.0), 18.0, 1e-15);
}

TEST(Ccvt, BadOptionsAreRefused) {
  const TriMesh cube = test::make_cube();
  EXPECT_THROW(segment_ccvt(cube, {.num_clusters = 13}), OptionError);
  EXPECT_THROW(segment_ccvt(cube, {.num_clusters = -1}), OptionError);
  EXPECT_THROW(segment_ccvt(cube, {.num_clusters = 0, .nozzle_radius_m = 0.0}), OptionError);
  EXPECT_THROW(segment_ccvt(cube, {.num_clusters = 4, .alpha2 = 1.5}), OptionError);
  EXPECT_THROW(segment_ccvt(cube, {.num_clusters = 4, .alpha2 = -0.1}), OptionError);
  EXPECT_THROW(segment_ccvt(cube, {.num_clusters = 4, .alpha3 = 1.0}), OptionError);
  EXPECT_THROW(segment_ccvt(cube, {.num_clusters = 4, .alpha4 = 1.0}), OptionError);
  EXPECT_THROW(segment_ccvt(cube, {.num_clusters = 4, .max_iterations = 0}), OptionError);
  // Asking for more clusters than faces is refused with the face count and
  // what to do; the nozzle rule instead falls back to one cluster per face,
  // with a warning (a 1 m cube holds about 38,000 nozzle discs).
  try {
    segment_ccvt(cube, {.num_clusters = 100});
    ADD_FAILURE() << "100 clusters on 12 faces were accepted";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("12 faces"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("at most one cluster per face"), std::string::npos) << e.what();
  }
  const Segmentation by_nozzle = segment_ccvt(cube);
  EXPECT_EQ(by_nozzle.clusters.size(), 12u);
  ASSERT_FALSE(by_nozzle.warnings.empty());
  EXPECT_NE(by_nozzle.warnings.front().find("only 12 faces"), std::string::npos) << by_nozzle.warnings.front();
  EXPECT_THROW(parse_metric("l3"), OptionError);
}

TEST(Ccvt, ArtifactsRoundTrip) {
  const TriMesh sphere = test::make_icosphere(3, 0.05);
  const Segmentation seg = segment_ccvt(sphere, {.num_clusters = 30});
  const auto colours = cluster_colours(seg);
  for (const auto& c : seg.clusters)
    for (const auto nb : c.neighbors) EXPECT_NE(colours[c.id], colours[nb]) << c.id << " and " << nb;
  test::TempDir dir;
  test::write_text(dir / "clusters.ply", clusters_ply(sphere, seg));
  const LoadedMesh back = read_mesh(dir / "clusters.ply");
  EXPECT_EQ(back.mesh.num_faces(), sphere.num_faces());
  EXPECT_TRUE(back.report.closed);
  const Json j = segmentation_to_json(seg, {.num_clusters = 30});
  EXPECT_EQ(j["num_clusters"], 30);
  EXPECT_EQ(j["face_cluster"].size(), static_cast<std::size_t>(sphere.num_faces()));
  for (const char* key : {"id", "generator", "generator_face", "normal", "area_m2", "num_faces", "neighbors"}) {
    EXPECT_TRUE(j["clusters"][0].contains(key)) << key;
  }
  for (const char* key : {"area_sd_m2", "rsd_pct", "f_unreach_pct"}) EXPECT_TRUE(j["metrics"].contains(key)) << key;
}

// The whole catalogue: every mesh gets a valid segmentation with the default
// nozzle (m from the area), or a clear error.
TEST(CcvtCatalogue, EveryMeshSegments) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  int segmented = 0;
  for (const fs::path& path : test::catalogue_meshes(dir)) {
    SCOPED_TRACE(path.filename().string());
    const LoadedMesh loaded = read_mesh(path);
    const std::int32_t m =
        std::min(loaded.mesh.num_faces(), clusters_for_nozzle(loaded.mesh.total_area(), 0.005 * std::sqrt(2.0)));
    // Keep the suite fast: at most 400 clusters, the paper's scale.
    const std::int32_t clusters = std::min(m, 400);
    const Segmentation seg = segment_ccvt(loaded.mesh, {.num_clusters = clusters});
    expect_valid(loaded.mesh, seg, std::max(clusters, seg.num_parts));
    // The assignment returned is the best one seen, never worse than the first;
    // strictly better wherever Lloyd has room to move (several faces per cluster).
    EXPECT_LE(seg.energy, seg.energy_history.front());
    EXPECT_EQ(seg.energy, seg.energy_history[seg.best_iteration]);
    if (seg.iterations > 1 && clusters >= 2 && clusters * 3 <= loaded.mesh.num_faces()) {
      EXPECT_LT(seg.energy, seg.energy_history.front());
    }
    ++segmented;
  }
  EXPECT_GE(segmented, 40);
}

TEST(CcvtCatalogue, NormalCostLowersUnreachableFaces) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  for (const char* name : {"fandisk.ply", "bumpy_cube.ply"}) {
    SCOPED_TRACE(name);
    const LoadedMesh loaded = read_mesh(dir / name);
    const Segmentation l1n = segment_ccvt(loaded.mesh, {.num_clusters = 50, .metric = CcvtMetric::kL1n});
    const Segmentation l2 = segment_ccvt(loaded.mesh, {.num_clusters = 50, .metric = CcvtMetric::kL2});
    EXPECT_LT(l1n.metrics.f_unreach_pct, l2.metrics.f_unreach_pct);
  }
  const LoadedMesh bunny = read_mesh(dir / "bun_zipper.ply");
  EXPECT_EQ(clusters_for_nozzle(bunny.mesh.total_area(), 0.005 * std::sqrt(2.0)), 364);
}

}  // namespace
}  // namespace coverpath
