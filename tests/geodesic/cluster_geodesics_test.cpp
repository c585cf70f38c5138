#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/geodesic/cgal_geodesic.h"

#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <set>
#include <tuple>

namespace coverpath {
namespace {

// A hand-made segmentation of a flat 30 × 10 cm strip of 1 cm cells in which
// the geodesic between the generators of A and B differs with the patch it
// is measured on. A is the left third plus a strip along the top edge, B the
// right third; under A's strip lies E (one row), and under E the left column
// C and the block K. A touches B, C and E; B touches A, E and K. So A's
// patch (A and its neighbours) lacks K and B's patch lacks C, and each run
// must go round the block the other one may cross.
struct Blocks {
  static constexpr int kNx = 30, kNy = 10;
  static constexpr double kCell = 0.01;
  enum : std::int32_t { kA, kB, kC, kE, kK };
  TriMesh mesh = test::make_rect_grid(kNx, kNy, kNx * kCell, kNy * kCell);
  Segmentation seg;

  static std::int32_t label(int i, int j) {
    if (i >= 20) return kB;
    if (i < 10 || j == 9) return kA;
    if (j == 8) return kE;
    return i == 10 ? kC : kK;
  }
  static std::int32_t face_of(int i, int j) { return 2 * (j * kNx + i); }

  Blocks() {
    seg.face_cluster.resize(static_cast<std::size_t>(mesh.num_faces()));
    for (int j = 0; j < kNy; ++j)
      for (int i = 0; i < kNx; ++i) seg.face_cluster[face_of(i, j)] = seg.face_cluster[face_of(i, j) + 1] = label(i, j);
    seg.clusters.resize(5);
    // Generators at the centroid of the first face of a cell in each block.
    const std::pair<int, int> at[5] = {{1, 1}, {28, 1}, {10, 3}, {15, 8}, {15, 3}};
    std::vector<std::set<std::int32_t>> adjacent(5);
    for (std::int32_t e = 0; e < mesh.num_edges(); ++e) {
      const auto faces = mesh.edge_faces().row(e);
      for (const auto f : faces)
        for (const auto g : faces)
          if (seg.face_cluster[f] != seg.face_cluster[g]) adjacent[seg.face_cluster[f]].insert(seg.face_cluster[g]);
    }
    for (std::int32_t c = 0; c < 5; ++c) {
      Cluster& cl = seg.clusters[c];
      cl.id = c;
      cl.generator_face = face_of(at[c].first, at[c].second);
      cl.generator = mesh.centroid(cl.generator_face);
      cl.generator_barycentric = Eigen::Vector3d::Constant(1.0 / 3.0);
      cl.neighbors.assign(adjacent[c].begin(), adjacent[c].end());
    }
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
      seg.clusters[seg.face_cluster[f]].area_m2 += mesh.face_areas()[f];
      ++seg.clusters[seg.face_cluster[f]].num_faces;
    }
    seg.num_parts = 1;
  }
};

// A's patch lacks K and B's lacks C, so on either alone the run from one
// end must go round a block; measured on both together (the clusters of A,
// B and all their neighbours), the pair gets the straight line across.
TEST(ClusterGeodesics, APairIsMeasuredOnBothEndsPatchesTogether) {
  const Blocks b;
  ASSERT_EQ(b.seg.clusters[Blocks::kA].neighbors, (std::vector<std::int32_t>{Blocks::kB, Blocks::kC, Blocks::kE}));
  ASSERT_EQ(b.seg.clusters[Blocks::kB].neighbors, (std::vector<std::int32_t>{Blocks::kA, Blocks::kE, Blocks::kK}));
  const Eigen::Vector3d za = b.seg.clusters[Blocks::kA].generator, zb = b.seg.clusters[Blocks::kB].generator;
  // The taut strings round the blocks, by hand (metres): from A over K's top
  // edge (11, 8) → (20, 8) cm, and from B over C's top edge (11, 8) → (10, 8).
  const Eigen::Vector3d k_left(0.11, 0.08, 0), k_right(0.20, 0.08, 0), c_left(0.10, 0.08, 0);
  const double from_a = (za - k_left).norm() + 0.09 + (k_right - zb).norm();
  const double from_b = (zb - k_left).norm() + 0.01 + (c_left - za).norm();
  ASSERT_GT(from_a, 1.02 * from_b);  // the two patches really differ
  ASSERT_GT(from_b, 1.1 * (za - zb).norm());
  // Each patch alone, measured directly: the runs round the blocks.
  for (const auto& [source, target, cut, expected] :
       {std::tuple{Blocks::kA, Blocks::kB, Blocks::kK, from_a}, std::tuple{Blocks::kB, Blocks::kA, Blocks::kC, from_b}}) {
    std::vector<std::int32_t> faces;
    for (std::int32_t f = 0; f < b.mesh.num_faces(); ++f)
      if (b.seg.face_cluster[f] != cut) faces.push_back(f);
    CgalGeodesic geo(b.mesh, faces);
    geo.set_source({b.seg.clusters[source].generator_face, Eigen::Vector3d::Constant(1.0 / 3.0)});
    const auto direct = geo.distance({b.seg.clusters[target].generator_face, Eigen::Vector3d::Constant(1.0 / 3.0)});
    ASSERT_TRUE(direct.has_value());
    EXPECT_NEAR(*direct, expected, 1e-9);
  }

  for (const bool crop : {true, false}) {
    SCOPED_TRACE(crop ? "cropped patches" : "whole patches");
    const ClusterGeodesics g = cluster_geodesics(b.mesh, b.seg, {.crop_patches = crop});
    EXPECT_EQ(g.unreachable_pairs, 0);
    std::set<std::pair<std::int32_t, std::int32_t>> seen;
    for (const AdjacentPair& p : g.pairs) {
      EXPECT_LT(p.a, p.b);
      EXPECT_TRUE(seen.emplace(p.a, p.b).second) << "measured once";
      // Every pair runs from z_a to z_b, whichever end measured it; on a
      // flat strip with all of both patches, that is the straight line.
      const Eigen::Vector3d from = b.seg.clusters[p.a].generator, to = b.seg.clusters[p.b].generator;
      EXPECT_NEAR(p.length_m, (from - to).norm(), 1e-9) << p.a << "-" << p.b;
      EXPECT_NEAR(p.path.length, p.length_m, 1e-12);
      ASSERT_GE(p.path.points.size(), 2u);
      EXPECT_NEAR((p.path.points.front() - from).norm(), 0.0, 1e-9);
      EXPECT_NEAR((p.path.points.back() - to).norm(), 0.0, 1e-9);
    }
    EXPECT_EQ(seen.size(), 8u);  // A–B, A–C, A–E, B–E, B–K, C–E, C–K, E–K
  }
  // From both ends, each on its own patch (the method before): the shorter
  // run round a block, turned round to run from z_a when B's.
  const ClusterGeodesics both = cluster_geodesics(b.mesh, b.seg, {.both_ends = true});
  EXPECT_EQ(both.pairs.size(), 8u);
  for (const AdjacentPair& p : both.pairs) {
    if (p.a != Blocks::kA || p.b != Blocks::kB) continue;
    EXPECT_NEAR(p.length_m, from_b, 1e-9);
    ASSERT_GE(p.path.points.size(), 2u);
    EXPECT_NEAR((p.path.points.front() - za).norm(), 0.0, 1e-9);
    EXPECT_NEAR((p.path.points.back() - zb).norm(), 0.0, 1e-9);
  }
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

// The kernel is a choice: CGAL's, given through the options, measures the
// same pairs and the same distances within r_c as the own one.
TEST(ClusterGeodesics, CgalsKernelGivesTheSameAnswers) {
  const TriMesh sphere = test::make_icosphere(4, 0.05);
  const Segmentation seg = segment_ccvt(sphere, {.num_clusters = 30});
  ClusterGeodesicsOptions with_cgal;
  with_cgal.exact_radius_m = 0.02;
  ClusterGeodesicsOptions own = with_cgal;
  with_cgal.kernel = cgal_geodesic_kernel();
  const ClusterGeodesics a = cluster_geodesics(sphere, seg, own), b = cluster_geodesics(sphere, seg, with_cgal);
  ASSERT_EQ(a.pairs.size(), b.pairs.size());
  for (std::size_t k = 0; k < a.pairs.size(); ++k) {
    EXPECT_EQ(a.pairs[k].a, b.pairs[k].a);
    EXPECT_NEAR(a.pairs[k].length_m, b.pairs[k].length_m, 1e-9 * b.pairs[k].length_m);
  }
  int compared = 0;
  for (std::size_t i = 0; i < a.patch_faces.size(); ++i) {
    ASSERT_EQ(a.patch_faces[i], b.patch_faces[i]);
    for (std::size_t k = 0; k < a.patch_faces[i].size(); ++k) {
      if (b.patch_distances[i][k] < 0.0 || b.patch_distances[i][k] > 0.02) continue;
      EXPECT_NEAR(a.patch_distances[i][k], b.patch_distances[i][k], 1e-12 + 1e-9 * b.patch_distances[i][k]) << i << " " << k;
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000);
}

}  // namespace
}  // namespace coverpath
