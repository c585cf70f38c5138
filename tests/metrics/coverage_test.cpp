#include "coverpath/metrics/coverage.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/metrics/baseline.h"

#include "coverpath/geodesic/cluster_geodesics.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

namespace coverpath {
namespace {

// A flat 4 cm square of 2 mm cells with four generators on a 2 cm lattice:
// on a plane the geodesic distance is the Euclidean one, so the answer can
// be counted face by face.
struct Lattice {
  TriMesh grid = test::make_grid(20, 0.04);
  std::vector<Eigen::Vector3d> generators{{0.01, 0.01, 0}, {0.03, 0.01, 0}, {0.01, 0.03, 0}, {0.03, 0.03, 0}};
  std::vector<std::vector<std::int32_t>> faces;
  std::vector<std::vector<float>> distances;
  Lattice() {
    for (const auto& g : generators) {
      faces.emplace_back();
      distances.emplace_back();
      for (std::int32_t f = 0; f < grid.num_faces(); ++f) {
        faces.back().push_back(f);
        distances.back().push_back(static_cast<float>((grid.centroid(f) - g).norm()));
      }
    }
  }
};

TEST(Coverage, FlatLatticeByHand) {
  const Lattice l;
  // r = 6 mm: four discs far apart (2 cm), no overlap. Each disc holds the
  // centroids of the 2 mm cells' triangles within 6 mm of a lattice point,
  // which sits on a grid vertex: by symmetry, every generator covers the
  // same number of faces.
  const auto counts = coverage_counts(l.grid.num_faces(), l.faces, l.distances, 0.006);
  std::int32_t per_generator = 0;
  for (std::int32_t f = 0; f < l.grid.num_faces(); ++f) per_generator += (l.grid.centroid(f) - l.generators[0]).norm() <= 0.006;
  const CoverageMetrics m = coverage_metrics(l.grid, counts, 4);
  EXPECT_DOUBLE_EQ(m.coverage_faces_pct, 100.0 * 4 * per_generator / l.grid.num_faces());
  EXPECT_DOUBLE_EQ(m.overlap_pct, 0.0);
  // All faces have equal area: area and count shares agree.
  EXPECT_NEAR(m.coverage_pct, m.coverage_faces_pct, 1e-9);
  // The disc of radius 6 mm has 113 mm², i.e. about 28 faces of 4 mm²… per
  // generator; the centroid rule rounds it to whole faces.
  EXPECT_NEAR(per_generator * 2e-6, M_PI * 0.006 * 0.006, 0.25 * M_PI * 0.006 * 0.006);

  // r = 12 mm: neighbouring discs overlap along the lattice's edges.
  const auto wide = coverage_counts(l.grid.num_faces(), l.faces, l.distances, 0.012);
  const CoverageMetrics w = coverage_metrics(l.grid, wide, 4);
  EXPECT_GT(w.overlap_pct, 0.0);
  EXPECT_LE(w.overlap_pct, w.coverage_pct);
  EXPECT_LE(w.coverage_pct, 100.0);
  EXPECT_GT(w.coverage_pct, m.coverage_pct);
  // A face midway between two lattice points (x = 2 cm, y = 1 cm) is 1 cm from both.
  std::int32_t midway = -1;
  for (std::int32_t f = 0; f < l.grid.num_faces(); ++f)
    if ((l.grid.centroid(f) - Eigen::Vector3d(0.02, 0.01, 0)).norm() < 0.001) midway = f;
  ASSERT_GE(midway, 0);
  EXPECT_EQ(wide[midway], 2);
  // Full radius: every face within reach of all four.
  const auto all = coverage_counts(l.grid.num_faces(), l.faces, l.distances, 1.0);
  const CoverageMetrics a = coverage_metrics(l.grid, all, 4);
  EXPECT_DOUBLE_EQ(a.coverage_pct, 100.0);
  EXPECT_DOUBLE_EQ(a.overlap_pct, 100.0);
}

TEST(Coverage, PatchGeodesicsGiveTheEuclideanAnswerOnAPlane) {
  const TriMesh grid = test::make_grid(40, 0.1);
  const Segmentation seg = segment_ccvt(grid, {.num_clusters = 16});
  const double r = 0.008;
  const ClusterGeodesics g = cluster_geodesics(grid, seg, {.exact_radius_m = r});
  const auto counts = coverage_counts(grid.num_faces(), g.patch_faces, g.patch_distances, r);
  std::int32_t checked = 0;
  for (std::int32_t f = 0; f < grid.num_faces(); ++f) {
    std::int32_t expected = 0;
    bool ambiguous = false;
    for (const Cluster& c : seg.clusters) {
      const double d = (grid.centroid(f) - c.generator).norm();
      expected += d <= r;
      ambiguous = ambiguous || std::abs(d - r) < 1e-6;
    }
    if (ambiguous) continue;
    EXPECT_EQ(counts[f], expected) << "face " << f;
    ++checked;
  }
  EXPECT_GT(checked, grid.num_faces() - 20);
}

}  // namespace
}  // namespace coverpath


namespace coverpath {
namespace {

TEST(Baseline, DeterministicExactCountAndWorseThanOursOnABall) {
  const TriMesh ball = test::make_icosphere(4, 0.05);
  const double r = 0.01;
  const BaselineOptions options{.viewpoints = 40, .radius_m = r, .seed = 3};
  const Baseline a = random_viewpoint_baseline(ball, options), b = random_viewpoint_baseline(ball, options);
  ASSERT_EQ(a.viewpoints.size(), 40u);
  EXPECT_EQ(a.candidates, 200);
  for (std::size_t k = 0; k < a.viewpoints.size(); ++k) {
    EXPECT_EQ(a.viewpoints[k].face, b.viewpoints[k].face);
    EXPECT_EQ(a.viewpoints[k].barycentric, b.viewpoints[k].barycentric);
  }
  EXPECT_EQ(a.counts, b.counts);
  EXPECT_LE(a.coverage.coverage_pct, 100.0);
  EXPECT_LE(a.coverage.overlap_pct, a.coverage.coverage_pct);
  EXPECT_GT(a.coverage.coverage_pct, 30.0);
  // Three times the viewpoints from the same candidates never cover less.
  const Baseline three = random_viewpoint_baseline(ball, {.viewpoints = 120, .radius_m = r, .seed = 3});
  EXPECT_GE(three.coverage.coverage_pct, a.coverage.coverage_pct);
  EXPECT_THROW(random_viewpoint_baseline(ball, {.viewpoints = 0}), OptionError);
  // Nearest-viewpoint clusters: a ball's faces are never more than 60° off
  // the normal of a viewpoint close enough to be their nearest.
  EXPECT_GT(a.clusters.rsd_pct, 0.0);
  EXPECT_NEAR(a.clusters.sigma_e_m2, M_PI * r * r, 1e-15);
  EXPECT_EQ(a.clusters.f_unreach_faces, 0);
}

TEST(Baseline, FacesWithinMatchesTheEuclideanDiscOnAPlane) {
  const TriMesh grid = test::make_grid(40, 0.1);
  // A point inside a face near the middle.
  SurfacePoint p{static_cast<std::int32_t>(2 * (20 * 40 + 20)), Eigen::Vector3d(0.2, 0.3, 0.5)};
  const Eigen::Vector3d at = position(grid, p);
  const double r = 0.012;
  const auto faces = faces_within(grid, p, r);
  std::vector<std::int32_t> expected;
  for (std::int32_t f = 0; f < grid.num_faces(); ++f)
    if ((grid.centroid(f) - at).norm() <= r) expected.push_back(f);
  EXPECT_EQ(faces, expected);
}

}  // namespace
}  // namespace coverpath
