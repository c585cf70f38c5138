// The own kernel against closed forms and against CGAL's exact geodesics
// (the oracle), on generated meshes, on meshes with injected defects, and on
// the shared meshes' cluster-sized patches.
#include "coverpath/geodesic/cgal_geodesic.h"
#include "coverpath/geodesic/wavefront_geodesic.h"

#include "coverpath/geodesic/exact_geodesic.h"
#include "coverpath/io/read_mesh.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <random>

namespace coverpath {
namespace {

// Every centroid's distance from `source`, by both kernels, on `faces`
// (empty: the whole mesh): equal to 1e-9 relative, and reachable alike.
// CGAL's sweep from a source exactly on an edge is wrong (a third off on an
// icosphere): its source moves 1e-12 into the face.
void expect_same_as_cgal(const TriMesh& mesh, const SurfacePoint& source, std::span<const std::int32_t> faces = {}) {
  CgalGeodesic cgal(mesh, faces);
  WavefrontGeodesic own(mesh, faces);
  ASSERT_EQ(cgal.num_rejected_faces(), 0);
  SurfacePoint inside = source;
  inside.barycentric = (source.barycentric.array() + 1e-12).matrix() / (1.0 + 3e-12);
  cgal.set_source(inside);
  own.set_source(source);
  std::vector<std::int32_t> all;
  if (faces.empty()) {
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) all.push_back(f);
    faces = all;
  }
  const std::vector<double> want = cgal.distances_to_centroids(faces), got = own.distances_to_centroids(faces);
  for (std::size_t k = 0; k < faces.size(); ++k) {
    ASSERT_EQ(got[k] < 0.0, want[k] < 0.0) << "face " << faces[k];
    EXPECT_NEAR(got[k], want[k], 1e-9 * std::max(want[k], 1e-3)) << "face " << faces[k] << " from face " << source.face;
  }
}

TEST(WavefrontGeodesic, FlatGridDistanceIsEuclidean) {
  const TriMesh grid = test::make_grid(12, 1.0);
  WavefrontGeodesic geo(grid);
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 30; ++trial) {
    const SurfacePoint s = test::random_point(grid, rng), t = test::random_point(grid, rng);
    geo.set_source(s);
    const std::optional<double> d = geo.distance(t);
    ASSERT_TRUE(d.has_value());
    EXPECT_NEAR(*d, (position(grid, s) - position(grid, t)).norm(), 1e-12);
  }
}

// Across an edge of the cube: the unfolded straight line.
TEST(WavefrontGeodesic, CubeGeodesicUnfolds) {
  const TriMesh cube = test::make_cube(2.0);
  auto near_point = [&](const Eigen::Vector3d& p) {
    std::int32_t best = 0;
    for (std::int32_t f = 1; f < cube.num_faces(); ++f)
      if ((cube.centroid(f) - p).norm() < (cube.centroid(best) - p).norm()) best = f;
    return SurfacePoint{best, Eigen::Vector3d::Constant(1.0 / 3.0)};
  };
  const SurfacePoint top = near_point({1.0, 1.0, 2.0}), side = near_point({2.0, 1.0, 1.0});
  WavefrontGeodesic geo(cube);
  geo.set_source(top);
  const Eigen::Vector3d a = position(cube, top), b = position(cube, side);
  // Unfold the side face x = 2 up into the plane z = 2: (2 + (2 - z), y).
  const double unfolded = std::hypot(2.0 + (2.0 - b.z()) - a.x(), b.y() - a.y());
  ASSERT_TRUE(geo.distance(side).has_value());
  EXPECT_NEAR(*geo.distance(side), unfolded, 1e-12);
}

// An open 16-sided tube (a prism without its caps) unrolls into a flat strip
// exactly, so a geodesic is the shorter of the two straight lines round it.
TEST(WavefrontGeodesic, TubeGeodesicUnrolls) {
  constexpr int kSides = 16, kRows = 6;
  constexpr double kRadius = 0.05, kHeight = 0.12;
  Eigen::MatrixX3d v((kRows + 1) * kSides, 3);
  for (int k = 0; k <= kRows; ++k)
    for (int i = 0; i < kSides; ++i) {
      const double a = 2.0 * M_PI * i / kSides;
      v.row(k * kSides + i) << kRadius * std::cos(a), kRadius * std::sin(a), kHeight * k / kRows;
    }
  Eigen::MatrixX3i f(2 * kRows * kSides, 3);
  // Per face corner, its place in the strip: (side i's start along the perimeter, z).
  std::vector<std::array<Eigen::Vector2d, 3>> strip;
  const double side = 2.0 * kRadius * std::sin(M_PI / kSides), perimeter = kSides * side;
  for (int k = 0; k < kRows; ++k)
    for (int i = 0; i < kSides; ++i) {
      const int j = (i + 1) % kSides, row = 2 * (k * kSides + i);
      f.row(row) << k * kSides + i, k * kSides + j, (k + 1) * kSides + j;
      f.row(row + 1) << k * kSides + i, (k + 1) * kSides + j, (k + 1) * kSides + i;
      const Eigen::Vector2d p0(i * side, v(k * kSides, 2)), p1((i + 1) * side, v(k * kSides, 2)),
          q0(i * side, v((k + 1) * kSides, 2)), q1((i + 1) * side, v((k + 1) * kSides, 2));
      strip.push_back({p0, p1, q1});
      strip.push_back({p0, q1, q0});
    }
  const TriMesh tube(v, f);
  WavefrontGeodesic geo(tube);
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 40; ++trial) {
    const SurfacePoint s = test::random_point(tube, rng), t = test::random_point(tube, rng);
    auto unrolled = [&](const SurfacePoint& p) {
      const auto& c = strip[static_cast<std::size_t>(p.face)];
      return Eigen::Vector2d(p.barycentric[0] * c[0] + p.barycentric[1] * c[1] + p.barycentric[2] * c[2]);
    };
    const Eigen::Vector2d a = unrolled(s), b = unrolled(t);
    const double round = std::abs(a.x() - b.x());
    const double expected = std::hypot(std::min(round, perimeter - round), a.y() - b.y());
    geo.set_source(s);
    const std::optional<double> d = geo.distance(t);
    ASSERT_TRUE(d.has_value());
    EXPECT_NEAR(*d, expected, 1e-12) << "trial " << trial;
  }
}

// A sphere's geodesics are no longer than the great circle's arc between
// the points' projections scaled in, and within the chord–arc gap.
TEST(WavefrontGeodesic, SphereBetweenChordAndArc) {
  const TriMesh sphere = test::make_icosphere(3, 1.0);
  WavefrontGeodesic geo(sphere);
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const SurfacePoint s = test::random_point(sphere, rng), t = test::random_point(sphere, rng);
    geo.set_source(s);
    const Eigen::Vector3d a = position(sphere, s), b = position(sphere, t);
    const double d = *geo.distance(t);
    EXPECT_GE(d, (a - b).norm() - 1e-12);
    EXPECT_LE(d, std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 1.0 + 1e-9);
  }
}

TEST(WavefrontGeodesic, MatchesCgalOnGeneratedMeshes) {
  std::mt19937_64 rng(7);
  for (const TriMesh& mesh : {test::make_icosphere(3, 0.05), test::make_cube(0.1), test::make_deep_hole(),
                              test::make_rect_grid(9, 5, 0.2, 0.1)}) {
    for (int trial = 0; trial < 6; ++trial) expect_same_as_cgal(mesh, test::random_point(mesh, rng));
  }
}

// Sources on an edge and on a vertex, and a patch with a boundary.
TEST(WavefrontGeodesic, SourcesOnEdgesAndVerticesMatchCgal) {
  const TriMesh sphere = test::make_icosphere(2, 0.1);
  for (std::int32_t f : {0, 17, 101}) {
    expect_same_as_cgal(sphere, {f, Eigen::Vector3d(0.3, 0.7, 0.0)});
    expect_same_as_cgal(sphere, {f, Eigen::Vector3d(0.0, 1.0, 0.0)});
  }
  std::vector<std::int32_t> half;
  for (std::int32_t f = 0; f < sphere.num_faces(); ++f)
    if (sphere.centroid(f).z() > -0.02) half.push_back(f);
  expect_same_as_cgal(sphere, {half[3], Eigen::Vector3d(0.2, 0.3, 0.5)}, half);
}

// Within the stop radius, the same distances as the full sweep; beyond it, none.
TEST(WavefrontGeodesic, StopRadiusKeepsWhatIsInside) {
  const TriMesh sphere = test::make_icosphere(3, 1.0);
  WavefrontGeodesic full(sphere), near(sphere);
  const SurfacePoint s{11, Eigen::Vector3d(0.2, 0.5, 0.3)};
  full.set_source(s);
  near.set_source(s, 0.6);
  int inside = 0;
  for (std::int32_t f = 0; f < sphere.num_faces(); ++f) {
    const SurfacePoint c{f, Eigen::Vector3d::Constant(1.0 / 3.0)};
    const double d = *full.distance(c);
    const std::optional<double> n = near.distance(c);
    if (d <= 0.6) {
      ++inside;
      ASSERT_TRUE(n.has_value()) << f;
      EXPECT_NEAR(*n, d, 1e-12);
    } else {
      EXPECT_FALSE(n.has_value()) << f;
    }
  }
  EXPECT_GT(inside, 20);
  EXPECT_LT(near.stats().windows, full.stats().windows);
  // With targets beyond the radius, it sweeps on until they are settled,
  // and no farther than it must.
  std::vector<SurfacePoint> targets;
  for (std::int32_t f = 0; f < sphere.num_faces() && targets.size() < 2; ++f) {
    const SurfacePoint t{f, Eigen::Vector3d(0.6, 0.2, 0.2)};
    if (*full.distance(t) > 0.6 && *full.distance(t) < 1.2) targets.push_back(t);
  }
  WavefrontGeodesic to_targets(sphere);
  to_targets.set_source(s, 0.2, targets);
  double farthest = 0.0;
  for (const SurfacePoint& t : targets) {
    ASSERT_TRUE(to_targets.distance(t).has_value());
    EXPECT_NEAR(*to_targets.distance(t), *full.distance(t), 1e-12);
    farthest = std::max(farthest, *full.distance(t));
  }
  ASSERT_EQ(targets.size(), 2u);
  EXPECT_LT(to_targets.stats().windows, full.stats().windows);
  for (std::int32_t f = 0; f < sphere.num_faces(); ++f) {  // what it does answer is exact
    const SurfacePoint c{f, Eigen::Vector3d::Constant(1.0 / 3.0)};
    if (const std::optional<double> d = to_targets.distance(c)) EXPECT_NEAR(*d, *full.distance(c), 1e-12) << f;
  }
}

// Defects that do not change the geometry do not change a distance:
// repeated faces, and a zero-area sliver glued into an edge.
TEST(WavefrontGeodesic, DuplicateAndZeroAreaFacesChangeNothing) {
  const TriMesh clean = test::make_icosphere(3, 0.05);
  // Every tenth face twice, with its corners turned.
  Faces faces(clean.num_faces() + clean.num_faces() / 10, 3);
  faces.topRows(clean.num_faces()) = clean.faces();
  for (std::int32_t k = 0; k < clean.num_faces() / 10; ++k) {
    const auto f = clean.faces().row(10 * k);
    faces.row(clean.num_faces() + k) << f[1], f[2], f[0];
  }
  const TriMesh doubled(clean.vertices(), faces);
  WavefrontGeodesic a(clean), b(doubled);
  EXPECT_EQ(b.num_duplicate_faces(), clean.num_faces() / 10);
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 5; ++trial) {
    const SurfacePoint s = test::random_point(clean, rng);
    a.set_source(s);
    b.set_source(s);
    for (std::int32_t f = 0; f < doubled.num_faces(); ++f) {
      const SurfacePoint c{f, Eigen::Vector3d::Constant(1.0 / 3.0)};
      const std::int32_t same = f < clean.num_faces() ? f : 10 * (f - clean.num_faces());
      EXPECT_NEAR(*b.distance(c), *a.distance({same, c.barycentric}), 1e-12) << f;
    }
  }
  // A grid whose middle row of vertices is doubled at one point by a
  // zero-area face: the split edge's two halves and the sliver between.
  const TriMesh grid = test::make_grid(6, 1.0);
  Vertices v(grid.num_vertices() + 1, 3);
  v.topRows(grid.num_vertices()) = grid.vertices();
  const std::int32_t e = grid.face_edges()(20, 0);
  const std::int32_t p = grid.edge_vertices()(e, 0), q = grid.edge_vertices()(e, 1);
  v.row(grid.num_vertices()) = 0.5 * (grid.vertices().row(p) + grid.vertices().row(q));
  const std::int32_t mid = grid.num_vertices();
  std::vector<Eigen::Vector3i> rows;
  for (std::int32_t f = 0; f < grid.num_faces(); ++f) {
    const auto c = grid.faces().row(f);
    int k = 0;
    while (k < 3 && grid.face_edges()(f, k) != e) ++k;
    if (k == 3) {
      rows.emplace_back(c[0], c[1], c[2]);
      continue;
    }
    // Split the face at the edge's midpoint.
    const std::int32_t a0 = c[k], a1 = c[(k + 1) % 3], a2 = c[(k + 2) % 3];
    rows.emplace_back(a0, mid, a2);
    rows.emplace_back(mid, a1, a2);
  }
  rows.emplace_back(p, mid, q);  // the sliver
  Faces split(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t k = 0; k < rows.size(); ++k) split.row(static_cast<Eigen::Index>(k)) = rows[k].transpose();
  const TriMesh slivered(v, split);
  WavefrontGeodesic geo(slivered);
  EXPECT_EQ(geo.num_degenerate_faces(), 1);
  for (int trial = 0; trial < 10; ++trial) {
    const SurfacePoint s = test::random_point(slivered, rng), t = test::random_point(slivered, rng);
    geo.set_source(s);
    ASSERT_TRUE(geo.distance(t).has_value());
    EXPECT_NEAR(*geo.distance(t), (position(slivered, s) - position(slivered, t)).norm(), 1e-12)
        << "from face " << s.face << " to face " << t.face << " of " << slivered.num_faces();
  }
}

// A fin: three faces on one edge. The wavefront passes from any of them to
// every other, as unfolding each pair flat says.
TEST(WavefrontGeodesic, NonManifoldEdgePassesIntoEveryFace) {
  Vertices v(5, 3);
  v << 0, 0, 0,  1, 0, 0,  0.5, 1, 0,  0.5, -1, 0,  0.5, 0, 1;
  Faces f(3, 3);
  f << 0, 1, 2,  1, 0, 3,  0, 1, 4;
  const TriMesh fin(v, f);
  WavefrontGeodesic geo(fin);
  geo.set_source({0, Eigen::Vector3d::Constant(1.0 / 3.0)});
  const Eigen::Vector3d s = fin.centroid(0);  // (0.5, 1/3, 0)
  // Into face 1 (flat continuation): straight. Into the fin (face 2): unfold it into y < 0.
  EXPECT_NEAR(*geo.distance({1, Eigen::Vector3d::Constant(1.0 / 3.0)}), (fin.centroid(1) - s).norm(), 1e-12);
  EXPECT_NEAR(*geo.distance({2, Eigen::Vector3d::Constant(1.0 / 3.0)}), std::hypot(0.0, 1.0 / 3.0 + 1.0 / 3.0), 1e-12);
}

// A path on the surface, as long as the distance, from the source to the
// target, each segment inside one face, and straight where it crosses an
// edge (moving the crossing along the edge cannot shorten it).
void expect_sound_path(const TriMesh& mesh, const WavefrontGeodesic& geo, const SurfacePoint& s, const SurfacePoint& t) {
  const std::optional<GeodesicPath> path = geo.path(t);
  ASSERT_TRUE(path.has_value());
  ASSERT_GE(path->points.size(), 2u);
  EXPECT_NEAR(path->length, *geo.distance(t), 1e-9 * std::max(1.0, path->length));
  EXPECT_NEAR((path->points.front() - position(mesh, s)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((path->points.back() - position(mesh, t)).norm(), 0.0, 1e-12);
  ASSERT_EQ(path->points.size(), path->faces.size());
  for (std::size_t k = 0; k < path->points.size(); ++k) EXPECT_TRUE(test::on_face(mesh, path->faces[k], path->points[k])) << k;
  for (std::size_t k = 1; k < path->points.size(); ++k) {
    bool inside_one = false;
    for (std::int32_t f = 0; f < mesh.num_faces() && !inside_one; ++f) {
      inside_one = test::on_face(mesh, f, path->points[k - 1]) && test::on_face(mesh, f, path->points[k]);
    }
    EXPECT_TRUE(inside_one) << "segment " << k << " leaves the surface";
  }
  for (std::size_t k = 1; k + 1 < path->points.size(); ++k) {
    const Eigen::Vector3d p = path->points[k];
    for (std::int32_t e = 0; e < mesh.num_edges(); ++e) {
      const Eigen::Vector3d a = mesh.vertex(mesh.edge_vertices()(e, 0)), b = mesh.vertex(mesh.edge_vertices()(e, 1));
      const Eigen::Vector3d u = (b - a).normalized();
      const double x = (p - a).dot(u);
      if (x <= 1e-9 || x >= (b - a).norm() - 1e-9 || (a + x * u - p).norm() > 1e-12) continue;  // not inside this edge
      const Eigen::Vector3d in = (p - path->points[k - 1]).normalized(), out = (path->points[k + 1] - p).normalized();
      EXPECT_NEAR(in.dot(u), out.dot(u), 1e-7) << "bent at crossing " << k;
    }
  }
}

TEST(WavefrontGeodesic, PathsLieOnTheSurfaceAndAreLocallyShortest) {
  std::mt19937_64 rng(17);
  for (const TriMesh& mesh : {test::make_grid(8, 1.0), test::make_icosphere(2, 0.05), test::make_cube(0.1), test::make_deep_hole()}) {
    WavefrontGeodesic geo(mesh);
    CgalGeodesic cgal(mesh);
    for (int trial = 0; trial < 6; ++trial) {
      const SurfacePoint s = test::random_point(mesh, rng), t = test::random_point(mesh, rng);
      geo.set_source(s);
      expect_sound_path(mesh, geo, s, t);
      cgal.set_source(s);
      EXPECT_NEAR(geo.path(t)->length, cgal.path(t)->length, 1e-9);
    }
  }
}

// Repeated faces, fins and zero-area slivers, injected into clean meshes:
// every distance between points of the clean faces stays what it was.
TEST(WavefrontGeodesic, InjectedDefectsChangeNoDistance) {
  std::mt19937_64 rng(23);
  for (const TriMesh& clean : {test::make_icosphere(3, 0.05), test::make_deep_hole(), test::make_rect_grid(12, 6, 0.2, 0.1)}) {
    const test::DefectMesh dirty = test::inject_defects(clean, {.duplicates = 0.05, .fins = 0.03, .slivers = 0.03, .seed = 7});
    WavefrontGeodesic a(clean), b(dirty.mesh);
    const auto share = [&](double s) { return static_cast<std::int64_t>(s * clean.num_faces()); };
    EXPECT_EQ(b.num_duplicate_faces(), share(0.05));
    EXPECT_EQ(b.num_degenerate_faces(), share(0.03));
    for (int trial = 0; trial < 4; ++trial) {
      const SurfacePoint s = test::random_point(clean, rng);
      a.set_source(s);
      b.set_source(s);
      for (std::int32_t f = 0; f < clean.num_faces(); ++f) {
        const SurfacePoint c{f, Eigen::Vector3d(0.2, 0.3, 0.5)};
        ASSERT_TRUE(b.distance(c).has_value()) << f;
        EXPECT_NEAR(*b.distance(c), *a.distance(c), 1e-12 * (1.0 + *a.distance(c))) << f;
      }
      // A point on a repeated face or a fin is answered too.
      for (std::int32_t f = clean.num_faces(); f < dirty.mesh.num_faces(); ++f) {
        EXPECT_TRUE(b.distance({f, Eigen::Vector3d::Constant(1.0 / 3.0)}).has_value()) << f;
      }
    }
  }
}

// Every shared mesh's patches where CGAL runs (it rejects non-manifold
// patches): the same distances as CGAL.
TEST(WavefrontGeodesic, MatchesCgalOnEverySharedMeshsPatches) {
  const auto dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  std::mt19937_64 rng(11);
  int compared = 0;
  for (const std::filesystem::path& path : test::catalogue_meshes(dir)) {
    SCOPED_TRACE(path.filename().string());
    TriMesh mesh;
    try {
      mesh = read_mesh(path).mesh;
    } catch (const std::exception&) {
      continue;  // the reader's own tests say why
    }
    if (mesh.num_faces() < 4 || mesh.num_faces() > 150000) continue;
    for (int trial = 0; trial < 2; ++trial) {
      const SurfacePoint s = test::random_point(mesh, rng);
      // The faces near the source (a sixth of the part across), grown edge to edge.
      const double r = 0.15 * mesh.diagonal();
      std::vector<std::int32_t> patch{s.face};
      std::vector<std::uint8_t> seen(static_cast<std::size_t>(mesh.num_faces()), 0);
      seen[s.face] = 1;
      for (std::size_t at = 0; at < patch.size() && patch.size() < 3000; ++at) {
        for (int k = 0; k < 3; ++k) {
          const std::int32_t g = mesh.face_neighbors()(patch[at], k);
          if (g < 0 || seen[g] || (mesh.centroid(g) - mesh.centroid(s.face)).norm() > r) continue;
          seen[g] = 1;
          patch.push_back(g);
        }
      }
      std::sort(patch.begin(), patch.end());
      if (CgalGeodesic(mesh, patch).num_rejected_faces() > 0 || mesh.face_areas()(s.face) <= 0.0) continue;
      expect_same_as_cgal(mesh, s, patch);
      ++compared;
    }
  }
  EXPECT_GT(compared, 40);
}

}  // namespace
}  // namespace coverpath
