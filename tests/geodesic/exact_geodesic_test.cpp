#include "coverpath/geodesic/exact_geodesic.h"
#include "coverpath/geodesic/cgal_geodesic.h"

#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <random>

namespace coverpath {
namespace {

TEST(CgalGeodesic, FlatGridDistanceIsEuclidean) {
  const TriMesh grid = test::make_grid(10, 1.0);
  CgalGeodesic geo(grid);
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const SurfacePoint s = test::random_point(grid, rng), t = test::random_point(grid, rng);
    geo.set_source(s);
    const auto d = geo.distance(t);
    ASSERT_TRUE(d.has_value());
    EXPECT_NEAR(*d, (position(grid, s) - position(grid, t)).norm(), 1e-9);
    const auto path = geo.path(t);
    ASSERT_TRUE(path.has_value());
    EXPECT_NEAR(path->length, *d, 1e-9);
    EXPECT_NEAR((path->points.front() - position(grid, s)).norm(), 0.0, 1e-9);
    EXPECT_NEAR((path->points.back() - position(grid, t)).norm(), 0.0, 1e-9);
    ASSERT_EQ(path->points.size(), path->faces.size());
    for (std::size_t i = 0; i < path->points.size(); ++i) EXPECT_TRUE(test::on_face(grid, path->faces[i], path->points[i]));
  }
}

TEST(CgalGeodesic, CubeGeodesicUnfolds) {
  const TriMesh cube = test::make_cube(2.0);
  // Centre of the top face (z = 2) to the centre of the face x = 2: 1 + 1 = 2.
  auto centre_point = [&](const Eigen::Vector3d& p) {
    for (std::int32_t f = 0; f < cube.num_faces(); ++f) {
      if (test::on_face(cube, f, p)) {
        const Eigen::Vector3d a = cube.vertex(cube.faces()(f, 0)), b = cube.vertex(cube.faces()(f, 1)),
                              c = cube.vertex(cube.faces()(f, 2));
        Eigen::Matrix3d m;
        m << a, b, c;
        Eigen::Matrix<double, 4, 3> sys;
        sys << m, Eigen::RowVector3d::Ones();
        Eigen::Vector4d rhs;
        rhs << p, 1.0;
        return SurfacePoint{f, sys.colPivHouseholderQr().solve(rhs)};
      }
    }
    return SurfacePoint{};
  };
  const SurfacePoint top = centre_point({1.0, 1.0, 2.0}), side = centre_point({2.0, 1.0, 1.0});
  CgalGeodesic geo(cube);
  geo.set_source(top);
  EXPECT_NEAR(*geo.distance(side), 2.0, 1e-9);
  // Symmetric.
  geo.set_source(side);
  EXPECT_NEAR(*geo.distance(top), 2.0, 1e-9);
}

TEST(CgalGeodesic, PatchDistancesNeverBeatTheWholeMesh) {
  const TriMesh sphere = test::make_icosphere(3, 1.0);
  // Patch: faces whose centroid has z > -0.2 (a cap with a hole at the bottom).
  std::vector<std::int32_t> cap;
  for (std::int32_t f = 0; f < sphere.num_faces(); ++f) {
    if (sphere.centroid(f).z() > -0.2) cap.push_back(f);
  }
  CgalGeodesic whole(sphere), patch(sphere, cap);
  EXPECT_EQ(patch.num_rejected_faces(), 0);
  std::mt19937_64 rng(2);
  int compared = 0;
  for (int trial = 0; trial < 30; ++trial) {
    SurfacePoint s = test::random_point(sphere, rng), t = test::random_point(sphere, rng);
    if (!patch.contains(s.face) || !patch.contains(t.face)) continue;
    whole.set_source(s);
    patch.set_source(s);
    const double dw = *whole.distance(t), dp = *patch.distance(t);
    EXPECT_GE(dp, dw - 1e-12);
    ++compared;
  }
  EXPECT_GT(compared, 5);
  // Outside the patch: no answer.
  std::int32_t outside = 0;
  while (patch.contains(outside)) ++outside;
  EXPECT_FALSE(patch.distance({outside, Eigen::Vector3d::Constant(1.0 / 3.0)}).has_value());
}

TEST(CgalGeodesic, SymmetricAndTriangleInequalityOnASphere) {
  const TriMesh sphere = test::make_icosphere(2, 1.0);
  CgalGeodesic geo(sphere);
  std::mt19937_64 rng(3);
  std::vector<SurfacePoint> pts;
  for (int i = 0; i < 6; ++i) pts.push_back(test::random_point(sphere, rng));
  Eigen::MatrixXd d(6, 6);
  for (int i = 0; i < 6; ++i) {
    geo.set_source(pts[i]);
    for (int j = 0; j < 6; ++j) d(i, j) = *geo.distance(pts[j]);
  }
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(d(i, i), 0.0, 1e-12);
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(d(i, j), d(j, i), 1e-9);
      EXPECT_LE(d(i, j), (position(sphere, pts[i]) - position(sphere, pts[j])).norm() * M_PI / 2 + 1e-9);
      EXPECT_GE(d(i, j), (position(sphere, pts[i]) - position(sphere, pts[j])).norm() - 1e-12);
      for (int k = 0; k < 6; ++k) EXPECT_LE(d(i, j), d(i, k) + d(k, j) + 1e-9);
    }
  }
}

TEST(CgalGeodesic, InconsistentWindingIsRepairedInsideThePatch) {
  const TriMesh sphere = test::make_icosphere(2, 1.0);
  Faces flipped = sphere.faces();
  for (Eigen::Index f = 0; f < flipped.rows(); f += 3) std::swap(flipped(f, 1), flipped(f, 2));
  const TriMesh messy(sphere.vertices(), flipped);
  CgalGeodesic good(sphere), bad(messy);
  EXPECT_EQ(bad.num_rejected_faces(), 0);
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const SurfacePoint s = test::random_point(sphere, rng), t = test::random_point(sphere, rng);
    good.set_source(s);
    // The same points on the flipped faces: swap barycentrics 1 and 2 where flipped.
    auto remap = [&](SurfacePoint p) {
      if (p.face % 3 == 0) std::swap(p.barycentric[1], p.barycentric[2]);
      return p;
    };
    bad.set_source(remap(s));
    EXPECT_NEAR(*good.distance(t), *bad.distance(remap(t)), 1e-9);
  }
}

TEST(CgalGeodesic, DisconnectedPartsAreUnreachable) {
  const TriMesh two = test::concatenate(test::make_cube(1.0), test::make_icosphere(1, 0.3));
  CgalGeodesic geo(two);
  geo.set_source({0, Eigen::Vector3d::Constant(1.0 / 3.0)});
  EXPECT_FALSE(geo.distance({13, Eigen::Vector3d::Constant(1.0 / 3.0)}).has_value());
  EXPECT_TRUE(geo.distance({5, Eigen::Vector3d::Constant(1.0 / 3.0)}).has_value());
}

}  // namespace
}  // namespace coverpath
