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
  EXPECT_LT(w.overlap_pct, w.coverage_pct);
  EXPECT_LT(w.coverage_pct, 100.0);  // the corners of the square stay out of reach
  EXPECT_GT(w.coverage_pct, m.coverage_pct);
  // Equal faces: the area shares are the face-count shares, counted here.
  std::int32_t covered = 0, overlapped = 0;
  for (const std::int32_t c : wide) covered += c >= 1, overlapped += c >= 2;
  EXPECT_NEAR(w.coverage_pct, 100.0 * covered / l.grid.num_faces(), 1e-9);
  EXPECT_NEAR(w.overlap_pct, 100.0 * overlapped / l.grid.num_faces(), 1e-9);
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

// A flat strip of 8 columns whose widths double from 1 mm to 128 mm, two
// triangles each: face areas differ 128-fold, so coverage by area and by face
// count part ways, and each can be counted by hand.
TEST(Coverage, UnequalFacesByAreaAndByCountByHand) {
  Vertices v(18, 3);
  double x = 0.0;
  for (int k = 0; k <= 8; ++k) {
    v.row(2 * k) << x, 0.0, 0.0;
    v.row(2 * k + 1) << x, 0.01, 0.0;
    x += 0.001 * (1 << k);
  }
  Faces f(16, 3);
  for (int k = 0; k < 8; ++k) {
    f.row(2 * k) << 2 * k, 2 * k + 2, 2 * k + 3;
    f.row(2 * k + 1) << 2 * k, 2 * k + 3, 2 * k + 1;
  }
  const TriMesh strip(v, f);
  // Column k's two faces have area w_k · 1 cm / 2 each; the strip is 255 mm long.
  for (int k = 0; k < 8; ++k) ASSERT_NEAR(strip.face_areas()(2 * k), 0.5 * 0.001 * (1 << k) * 0.01, 1e-18);
  // Generator 0 reaches columns 0–3 (15 mm of 255), generator 1 columns 2 and
  // 7 (4 + 128 mm): covered 0–3 and 7 (143 mm), overlapped column 2 (4 mm);
  // a face listed beyond the radius (column 5 for generator 1) or with an
  // unknown distance (-1, column 6) does not count.
  const std::vector<std::vector<std::int32_t>> faces{{0, 1, 2, 3, 4, 5, 6, 7}, {4, 5, 14, 15, 10, 11, 12, 13}};
  const std::vector<std::vector<float>> distances{{0.001f, 0.001f, 0.002f, 0.002f, 0.003f, 0.003f, 0.004f, 0.004f},
                                                  {0.004f, 0.004f, 0.001f, 0.001f, 0.0051f, 0.0051f, -1.0f, -1.0f}};
  const auto counts = coverage_counts(strip.num_faces(), faces, distances, 0.005);
  EXPECT_EQ(counts, (std::vector<std::int32_t>{1, 1, 1, 1, 2, 2, 1, 1, 0, 0, 0, 0, 0, 0, 1, 1}));
  const CoverageMetrics m = coverage_metrics(strip, counts, 2);
  EXPECT_NEAR(m.coverage_pct, 100.0 * 143.0 / 255.0, 1e-9);
  EXPECT_NEAR(m.overlap_pct, 100.0 * 4.0 / 255.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.coverage_faces_pct, 100.0 * 10 / 16);
  EXPECT_DOUBLE_EQ(m.overlap_faces_pct, 100.0 * 2 / 16);
  EXPECT_EQ(m.viewpoints, 2);
}

// Shares are raw, never clamped: a count that would push them past their
// bounds is a bug upstream and is reported, not hidden.
TEST(Coverage, AnOverCountIsReportedNotClamped) {
  const TriMesh grid = test::make_grid(2, 0.01);
  const std::vector<std::vector<std::int32_t>> twice{{0, 1, 1}};
  const std::vector<std::vector<float>> near{{0.0f, 0.0f, 0.0f}};
  try {
    coverage_counts(grid.num_faces(), twice, near, 0.005);
    ADD_FAILURE() << "a face listed twice by one generator was counted as overlap";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInternal);
    EXPECT_NE(std::string(e.what()).find("face 1 twice"), std::string::npos) << e.what();
  }
  const std::vector<std::vector<std::int32_t>> outside{{0, 8}};
  const std::vector<std::vector<float>> two{{0.0f, 0.0f}};
  EXPECT_THROW(coverage_counts(grid.num_faces(), outside, two, 0.005), Error);
  const std::vector<std::vector<float>> short_list{{0.0f}};
  EXPECT_THROW(coverage_counts(grid.num_faces(), outside, short_list, 0.005), Error);
  // One count too few for the faces.
  const std::vector<std::int32_t> seven(7, 1);
  EXPECT_THROW(coverage_metrics(grid, seven, 1), Error);
  // Every face counted: exactly 100 %, with no clamp to get there.
  const CoverageMetrics all = coverage_metrics(grid, std::vector<std::int32_t>(8, 1), 1);
  EXPECT_EQ(all.coverage_pct, 100.0);
  EXPECT_EQ(all.overlap_pct, 0.0);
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

TEST(Baseline, DeterministicExactCountAndMonotoneOnABall) {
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

// Table I's ordering on a ball: at the paper's viewpoint count (m = A/σe),
// random viewpoints picked greedily cover less and overlap more than the
// CCVT generators, both measured by the same exact r_c rule.
TEST(Baseline, CoversLessAndOverlapsMoreThanOursAtTheNozzleCount) {
  const TriMesh ball = test::make_icosphere(4, 0.05);
  const double r = 0.01;
  const std::int32_t m = clusters_for_nozzle(ball.total_area(), r);
  ASSERT_EQ(m, 100);
  const Segmentation seg = segment_ccvt(ball, {.num_clusters = m});
  const ClusterGeodesics g = cluster_geodesics(ball, seg, {.exact_radius_m = r});
  const CoverageMetrics ours =
      coverage_metrics(ball, coverage_counts(ball.num_faces(), g.patch_faces, g.patch_distances, r), m);
  const Baseline bl = random_viewpoint_baseline(ball, {.viewpoints = m, .radius_m = r, .seed = 3});
  EXPECT_EQ(bl.coverage.viewpoints, ours.viewpoints);
  EXPECT_LT(bl.coverage.coverage_pct, ours.coverage_pct);
  EXPECT_GT(bl.coverage.overlap_pct, ours.overlap_pct);
  // Three times the random viewpoints buy (almost) full coverage with heavy overlap.
  const Baseline bl3 = random_viewpoint_baseline(ball, {.viewpoints = 3 * m, .radius_m = r, .seed = 3});
  EXPECT_GT(bl3.coverage.coverage_pct, ours.coverage_pct);
  EXPECT_GT(bl3.coverage.overlap_pct, 3 * ours.overlap_pct);
}

// The patch must hold every face a short geodesic crosses, also one whose
// centroid lies beyond r_c: here the only way from the source face to a
// face 4 mm away runs across a 4 cm sliver (centroid 14 mm away).
TEST(Baseline, FacesWithinCrossesAFaceWhoseCentroidIsOutOfReach) {
  Vertices v(5, 3);
  v << -0.002, 0.0, 0.0,  // v0
      0.001, 0.0, 0.0,    // v1
      0.001, 0.001, 0.0,  // v2
      0.04, 0.0005, 0.0,  // v3: the sliver's far tip
      -0.03, 0.003, 0.0;  // v4
  Faces f(3, 3);
  f << 0, 1, 2,  // the source face
      1, 3, 2,   // the sliver
      2, 3, 4;   // the face beyond it, its centroid 3.6 mm from the source's
  const TriMesh mesh(v, f);
  const double r = 0.012;
  ASSERT_GT((mesh.centroid(1) - mesh.centroid(0)).norm(), r);
  ASSERT_LT((mesh.centroid(2) - mesh.centroid(0)).norm(), 0.5 * r);
  EXPECT_EQ(faces_within(mesh, {0, Eigen::Vector3d::Constant(1.0 / 3.0)}, r), (std::vector<std::int32_t>{0, 2}));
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
