#include "coverpath/tour/coverage_tour.h"
#include "coverpath/geodesic/cgal_geodesic.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/segment/ccvt.h"
#include "coverpath/tour/tour_io.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <set>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

void expect_valid_tour(const TriMesh& mesh, const Segmentation& seg, const ClusterGeodesics& g, const CoverageTour& t) {
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  // Every generator exactly once.
  ASSERT_EQ(static_cast<std::int32_t>(t.order.size()), m);
  EXPECT_EQ(std::set<std::int32_t>(t.order.begin(), t.order.end()).size(), static_cast<std::size_t>(m));
  // Lengths: per part, the sum of matrix entries along its order.
  double total = 0.0;
  const std::vector<std::int32_t> piece = edge_connected_parts(mesh);  // a part tour per edge-connected piece
  for (const PartTour& p : t.parts) {
    std::vector<std::int32_t> ids;
    for (const auto& c : seg.clusters)
      if (piece[static_cast<std::size_t>(c.generator_face)] == p.part) ids.push_back(c.id);
    EXPECT_EQ(ids.size(), p.order.size());
    const CostMatrix cost = generator_cost_matrix(g, ids, m);
    // The completed matrix is a metric.
    for (Eigen::Index i = 0; i < cost.rows(); ++i) {
      EXPECT_EQ(cost(i, i), 0.0);
      for (Eigen::Index j = 0; j < cost.rows(); ++j) {
        EXPECT_EQ(cost(i, j), cost(j, i));
        for (Eigen::Index k = 0; k < cost.rows(); ++k) EXPECT_LE(cost(i, j), cost(i, k) + cost(k, j) + 1e-12);
      }
    }
    std::vector<std::int32_t> local;
    for (const auto c : p.order) local.push_back(static_cast<std::int32_t>(std::find(ids.begin(), ids.end(), c) - ids.begin()));
    EXPECT_NEAR(p.length_m, tour_length(cost, local, t.closed), 1e-12 * (1 + p.length_m));
    EXPECT_GE(p.gap_pct, -1e-9);
    EXPECT_LE(p.lower_bound_m, p.length_m * (1 + 1e-12));
    total += p.length_m;
  }
  EXPECT_NEAR(total, t.on_surface_m, 1e-12 * (1 + total));
  // Between parts no surface joins: straight through the air, from each
  // part's last generator (its first, when each tour closes) to the next
  // part's first, and back to the first part when closed.
  double air = 0.0;
  std::int32_t hops = 0;
  for (std::size_t p = 0; p < t.parts.size(); ++p) {
    const bool last = p + 1 == t.parts.size();
    if (last && !(t.closed && t.parts.size() > 1)) break;
    const auto& from = t.parts[p].order;
    const auto& to = t.parts[last ? 0 : p + 1].order;
    air += (seg.clusters[t.closed ? from.front() : from.back()].generator - seg.clusters[to.front()].generator).norm();
    ++hops;
  }
  EXPECT_EQ(t.hops, hops);
  EXPECT_NEAR(t.in_air_m, air, 1e-12 * (1 + air));
  EXPECT_NEAR(t.length_m, t.on_surface_m + t.in_air_m, 1e-12 * (1 + t.length_m));
  // The polyline lies on the surface, runs through the generators in order and
  // is exactly as long as the tour.
  ASSERT_EQ(t.polyline.size(), t.polyline_faces.size());
  for (std::size_t i = 0; i < t.polyline.size(); ++i) {
    ASSERT_GE(t.polyline_faces[i], 0);
    EXPECT_TRUE(test::on_face(mesh, t.polyline_faces[i], t.polyline[i], 1e-7)) << "point " << i;
  }
  EXPECT_NEAR(t.polyline_length_m, t.on_surface_m, 1e-9 * (1 + t.length_m));
  for (std::size_t p = 0; p < t.parts.size(); ++p) {
    const auto begin = static_cast<std::size_t>(t.polyline_part_starts[p]);
    const auto& first = seg.clusters[t.parts[p].order.front()].generator;
    EXPECT_LT((t.polyline[begin] - first).norm(), 1e-9);
    const std::size_t end = p + 1 < t.parts.size() ? static_cast<std::size_t>(t.polyline_part_starts[p + 1]) : t.polyline.size();
    const auto& last = seg.clusters[t.closed ? t.parts[p].order.front() : t.parts[p].order.back()].generator;
    EXPECT_LT((t.polyline[end - 1] - last).norm(), 1e-9);
  }
}

// A sphere with repeated faces, fins and zero-area slivers injected, each
// extra face in the cluster of the face it stands on: every adjacent pair
// gets its geodesic, as long as on the clean sphere, and the tour is the
// clean one.
TEST(CoverageTour, InjectedDefectsNeitherDropNorLengthenAPair) {
  const TriMesh clean = test::make_icosphere(4, 0.05);
  const Segmentation seg = segment_ccvt(clean, {.num_clusters = 40});
  const test::DefectMesh dirty = test::inject_defects(clean, {.duplicates = 0.05, .fins = 0.02, .slivers = 0.02, .seed = 3});
  Segmentation mapped = seg;
  mapped.face_cluster.clear();
  for (const std::int32_t f : dirty.origin) mapped.face_cluster.push_back(seg.face_cluster[f]);
  const ClusterGeodesics a = cluster_geodesics(clean, seg), b = cluster_geodesics(dirty.mesh, mapped);
  EXPECT_EQ(b.unreachable_pairs, 0);
  EXPECT_GT(b.duplicate_faces, 0);
  ASSERT_EQ(b.pairs.size(), a.pairs.size());
  for (std::size_t k = 0; k < a.pairs.size(); ++k) {
    EXPECT_EQ(b.pairs[k].a, a.pairs[k].a);
    EXPECT_EQ(b.pairs[k].b, a.pairs[k].b);
    EXPECT_NEAR(b.pairs[k].length_m, a.pairs[k].length_m, 1e-12) << k;
  }
  const CoverageTour ta = coverage_tour(clean, seg, a), tb = coverage_tour(dirty.mesh, mapped, b);
  expect_valid_tour(dirty.mesh, mapped, b, tb);
  EXPECT_EQ(tb.order, ta.order);
  EXPECT_NEAR(tb.length_m, ta.length_m, 1e-9);
  EXPECT_LT(tb.gap_pct, 1.0);
}

TEST(CoverageTour, SphereClosedAndOpen) {
  const TriMesh sphere = test::make_icosphere(4, 0.05);
  const Segmentation seg = segment_ccvt(sphere, {.num_clusters = 40});
  const ClusterGeodesics g = cluster_geodesics(sphere, seg);
  EXPECT_EQ(g.unreachable_pairs, 0);
  EXPECT_EQ(g.duplicate_faces, 0);
  // The largest sweep's memory is reported: some windows, and less than the
  // whole mesh's faces could ever hold a hundred each.
  EXPECT_GT(g.largest_sweep_bytes, 0);
  EXPECT_LT(g.largest_sweep_bytes, 100 * 200 * sphere.num_faces());
  // Every adjacent pair once, and each polyline joins its generators.
  std::size_t adjacent = 0;
  for (const auto& c : seg.clusters) adjacent += c.neighbors.size();
  EXPECT_EQ(g.pairs.size(), adjacent / 2);
  for (const AdjacentPair& p : g.pairs) {
    EXPECT_LT(p.a, p.b);
    EXPECT_LT((p.path.points.front() - seg.clusters[p.a].generator).norm(), 1e-9);
    EXPECT_LT((p.path.points.back() - seg.clusters[p.b].generator).norm(), 1e-9);
    EXPECT_GE(p.length_m, (seg.clusters[p.a].generator - seg.clusters[p.b].generator).norm() - 1e-12);
  }
  const CoverageTour closed = coverage_tour(sphere, seg, g);
  expect_valid_tour(sphere, seg, g, closed);
  const CoverageTour open = coverage_tour(sphere, seg, g, {.closed = false, .start = {.cluster = 7}});
  expect_valid_tour(sphere, seg, g, open);
  EXPECT_EQ(open.order.front(), 7);
  EXPECT_LT(open.length_m, closed.length_m);
  // A start point picks the nearest generator.
  const Eigen::Vector3d near = seg.clusters[11].generator * 1.01;
  const CoverageTour from_point = coverage_tour(sphere, seg, g, {.closed = false, .start = {.point = near}});
  EXPECT_EQ(from_point.order.front(), 11);
  EXPECT_THROW(coverage_tour(sphere, seg, g, {.closed = false, .start = {.cluster = 40}}), OptionError);
}

TEST(CoverageTour, PatchDistancesMatchTheWholeMesh) {
  const TriMesh sphere = test::make_icosphere(3, 0.05);
  const Segmentation seg = segment_ccvt(sphere, {.num_clusters = 24});
  const ClusterGeodesics g = cluster_geodesics(sphere, seg);
  CgalGeodesic whole(sphere);
  int equal = 0;
  for (const AdjacentPair& p : g.pairs) {
    const Cluster &a = seg.clusters[p.a], &b = seg.clusters[p.b];
    whole.set_source({a.generator_face, a.generator_barycentric});
    const double dw = *whole.distance({b.generator_face, b.generator_barycentric});
    EXPECT_GE(p.length_m, dw * (1 - 1e-12));
    equal += std::abs(p.length_m - dw) <= 1e-9 * dw;
  }
  EXPECT_GE(equal, static_cast<int>(0.9 * g.pairs.size()));
}

TEST(CoverageTour, CroppedPatchesGiveTheSameGeodesics) {
  const TriMesh sphere = test::make_icosphere(5, 0.05);
  const Segmentation seg = segment_ccvt(sphere, {.num_clusters = 80});
  const ClusterGeodesics full = cluster_geodesics(sphere, seg, {.crop_patches = false});
  const ClusterGeodesics cropped = cluster_geodesics(sphere, seg, {.exact_radius_m = 0.01, .crop_patches = true});
  EXPECT_LT(cropped.cropped_faces_total, full.cropped_faces_total);
  ASSERT_EQ(full.pairs.size(), cropped.pairs.size());
  for (std::size_t k = 0; k < full.pairs.size(); ++k) {
    EXPECT_EQ(full.pairs[k].a, cropped.pairs[k].a);
    EXPECT_EQ(full.pairs[k].b, cropped.pairs[k].b);
    EXPECT_NEAR(full.pairs[k].length_m, cropped.pairs[k].length_m, 1e-12);
  }
  // Distances to patch centroids agree wherever they are within the exact radius.
  for (std::size_t i = 0; i < seg.clusters.size(); ++i) {
    ASSERT_EQ(full.patch_faces[i], cropped.patch_faces[i]);
    for (std::size_t k = 0; k < full.patch_faces[i].size(); ++k) {
      const float d = full.patch_distances[i][k];
      if (d >= 0 && d <= 0.01) {
        EXPECT_NEAR(cropped.patch_distances[i][k], d, 1e-7);
      }
    }
  }
}

TEST(CoverageTour, SeparatePartsGetSeparateTours) {
  TriMesh b = test::make_icosphere(3, 0.03);
  const TriMesh shifted(b.vertices().rowwise() + Eigen::RowVector3d(0.2, 0, 0), b.faces());
  const TriMesh two = test::concatenate(test::make_icosphere(3, 0.04), shifted);
  const Segmentation seg = segment_ccvt(two, {.num_clusters = 30});
  const ClusterGeodesics g = cluster_geodesics(two, seg);
  const CoverageTour t = coverage_tour(two, seg, g);
  ASSERT_EQ(t.parts.size(), 2u);
  ASSERT_EQ(t.polyline_part_starts.size(), 2u);
  expect_valid_tour(two, seg, g, t);
  EXPECT_EQ(t.hops, 2);  // there and back
  EXPECT_GT(t.in_air_m, 0.0);
  EXPECT_FALSE(t.warnings.empty());
  // No path joins the parts: no geodesic pair crosses.
  for (const AdjacentPair& p : g.pairs) EXPECT_EQ(seg.clusters[p.a].part, seg.clusters[p.b].part);
  const Json j = tour_to_json(t, g, {});
  EXPECT_EQ(j["order"].size(), 30u);
  EXPECT_EQ(j["parts"].size(), 2u);
  EXPECT_EQ(j["hops"], 2);
  EXPECT_DOUBLE_EQ(j["length_m"].get<double>(), t.on_surface_m + t.in_air_m);
  const CoverageTour open = coverage_tour(two, seg, g, {.closed = false});
  expect_valid_tour(two, seg, g, open);
  EXPECT_EQ(open.hops, 1);
  EXPECT_FALSE(tour_ply(t).empty());
}

// A sheet folded at a right angle: one edge-connected piece, two smooth
// regions (the segmentation's parts when it keeps clusters off sharp edges).
// The tour crosses the fold on the surface, with no hop.
TEST(CoverageTour, SmoothRegionsOfOnePieceShareOneTour) {
  constexpr int n = 12;
  constexpr double h = 0.1 / n;
  Vertices v((2 * n + 1) * (n + 1), 3);
  for (int i = -n; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      v.row((i + n) * (n + 1) + j) = i >= 0 ? Eigen::RowVector3d(i * h, j * h, 0.0) : Eigen::RowVector3d(0.0, j * h, -i * h);
  Faces f(2 * 2 * n * n, 3);
  for (int i = 0; i < 2 * n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = (i + 1) * (n + 1) + j, row = 2 * (i * n + j);
      f.row(row) << a, b, b + 1;
      f.row(row + 1) << a, b + 1, a + 1;
    }
  const TriMesh sheet(v, f);
  const Segmentation seg = segment_ccvt(sheet, {.num_clusters = 20, .feature_angle_rad = M_PI / 3});
  ASSERT_EQ(seg.num_parts, 2);
  const ClusterGeodesics g = cluster_geodesics(sheet, seg);
  const CoverageTour t = coverage_tour(sheet, seg, g);
  expect_valid_tour(sheet, seg, g, t);
  ASSERT_EQ(t.parts.size(), 1u);
  EXPECT_EQ(t.hops, 0);
  EXPECT_EQ(t.in_air_m, 0.0);
  EXPECT_EQ(t.polyline_part_starts.size(), 1u);
  for (const std::string& w : t.warnings) EXPECT_EQ(w.find("separate parts"), std::string::npos) << w;
  // Some leg of the tour crosses the fold.
  bool crosses = false;
  for (std::size_t k = 0; k < t.order.size(); ++k) {
    const std::int32_t a = t.order[k], b = t.order[(k + 1) % t.order.size()];
    crosses = crosses || seg.clusters[a].part != seg.clusters[b].part;
  }
  EXPECT_TRUE(crosses);
}

// Inside one part, generators the graph cannot join (here: every pair
// between the sphere's two halves taken out) are joined by a hop through the
// air, counted, and the length is the true total, not a placeholder.
TEST(CoverageTour, AGraphCutInsideAPartIsCrossedThroughTheAir) {
  const TriMesh sphere = test::make_icosphere(3, 0.05);
  const Segmentation seg = segment_ccvt(sphere, {.num_clusters = 24});
  ClusterGeodesics g = cluster_geodesics(sphere, seg);
  auto north = [&](std::int32_t c) { return seg.clusters[c].generator.z() > 0.0; };
  std::erase_if(g.pairs, [&](const AdjacentPair& p) { return north(p.a) != north(p.b); });
  const CoverageTour t = coverage_tour(sphere, seg, g);
  ASSERT_EQ(t.parts.size(), 1u);
  EXPECT_GT(t.unreachable_pairs, 0);
  EXPECT_GE(t.hops, 2);  // over and back
  EXPECT_EQ(t.parts[0].hops, t.hops);
  EXPECT_GT(t.in_air_m, 0.0);
  EXPECT_NEAR(t.length_m, t.on_surface_m + t.in_air_m, 1e-12);
  EXPECT_LT(t.length_m, 2.0 * 24 * M_PI * 0.05);  // no prohibitive cost in it
  EXPECT_EQ(t.parts[0].lower_bound_m, 0.0);       // nor a bound over one
  EXPECT_EQ(t.gap_pct, 0.0);
  EXPECT_FALSE(t.warnings.empty());
}

// Every shared mesh up to 30,000 faces, defects and all: every adjacent pair
// of generators gets its geodesic, and the only hops are between parts.
TEST(CoverageTourCatalogue, NoPairIsDroppedOnAnySharedMesh) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  int meshes = 0;
  for (const fs::path& path : test::catalogue_meshes(dir)) {
    SCOPED_TRACE(path.filename().string());
    LoadedMesh loaded;
    try {
      loaded = read_mesh(path);
    } catch (const std::exception&) {
      continue;  // the reader's own tests say why
    }
    if (loaded.mesh.num_faces() < 8 || loaded.mesh.num_faces() > 30000) continue;
    const Segmentation seg = segment_ccvt(loaded.mesh, {.num_clusters = std::min(40, loaded.mesh.num_faces() / 4)});
    const ClusterGeodesics g = cluster_geodesics(loaded.mesh, seg, {.keep_patch_distances = false});
    EXPECT_EQ(g.unreachable_pairs, 0);
    const CoverageTour t = coverage_tour(loaded.mesh, seg, g, {.time_budget_s = 0.2});
    EXPECT_EQ(t.unreachable_pairs, 0);
    EXPECT_EQ(t.hops, seg.num_parts > 1 ? seg.num_parts : 0);
    EXPECT_TRUE(std::isfinite(t.length_m));
    ++meshes;
  }
  EXPECT_GT(meshes, 20);
}

// Small and medium real meshes: patch geodesics against whole-mesh ones.
TEST(CoverageTourCatalogue, PatchDistancesMatchTheWholeMeshOnRealParts) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  for (const char* name : {"tiny_knight.ply", "screwdriver.ply", "tiny_prusa_endstop_block.stl"}) {
    SCOPED_TRACE(name);
    const LoadedMesh loaded = read_mesh(dir / name);
    const Segmentation seg = segment_ccvt(loaded.mesh, {.num_clusters = 30});
    const ClusterGeodesics g = cluster_geodesics(loaded.mesh, seg);
    CgalGeodesic whole(loaded.mesh);
    int compared = 0, equal = 0;
    for (std::int32_t source = 0; source < 30; source += 6) {
      const Cluster& a = seg.clusters[source];
      whole.set_source({a.generator_face, a.generator_barycentric});
      for (const AdjacentPair& p : g.pairs) {
        if (p.a != source && p.b != source) continue;
        const Cluster& b = seg.clusters[p.a == source ? p.b : p.a];
        const double dw = *whole.distance({b.generator_face, b.generator_barycentric});
        EXPECT_GE(p.length_m, dw * (1 - 1e-12));
        equal += std::abs(p.length_m - dw) <= 1e-9 * dw;
        ++compared;
      }
    }
    EXPECT_GT(compared, 10);
    EXPECT_GE(equal, static_cast<int>(0.8 * compared)) << equal << " of " << compared;
  }
}

TEST(CoverageTourCatalogue, OpenMultiPartAndRealParts) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  for (const char* name : {"tiny_blobby_3cc.ply", "tiny_elephant_with_holes.ply", "tiny_prusa_y_belt_idler.stl",
                           "prusa_fan_shroud.stl", "tiny_knight.ply", "prusa_extruder_motor_plate.stl"}) {
    SCOPED_TRACE(name);
    const LoadedMesh loaded = read_mesh(dir / name);
    const Segmentation seg = segment_ccvt(loaded.mesh, {.num_clusters = 60});
    const ClusterGeodesics g = cluster_geodesics(loaded.mesh, seg);
    const CoverageTour t = coverage_tour(loaded.mesh, seg, g, {.time_budget_s = 0.2});
    EXPECT_EQ(t.parts.size(), static_cast<std::size_t>(seg.num_parts));
    // These parts are manifold: every adjacent pair has its geodesic, so the
    // whole tour is checked (no pair may be skipped for being unreachable).
    EXPECT_EQ(g.unreachable_pairs, 0);
    EXPECT_EQ(t.unreachable_pairs, 0);
    expect_valid_tour(loaded.mesh, seg, g, t);
  }
}

}  // namespace
}  // namespace coverpath
