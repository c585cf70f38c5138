// The capsule–mesh test of the collision checker (robot/detail/capsule_mesh)
// against brute force and against FCL, its library oracle.
#include "robot/detail/capsule_mesh.h"
#include "support/fixtures.h"

#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace coverpath {
namespace {
using namespace test;

// The least distance between sampled points of the segment and of the
// triangle (barycentric grid): an upper bound that the exact distance must
// not exceed, and that it approaches as the grid refines.
double sampled_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& t0,
                        const Eigen::Vector3d& t1, const Eigen::Vector3d& t2, int n) {
  double best = std::numeric_limits<double>::infinity();
  for (int s = 0; s <= n; ++s) {
    const Eigen::Vector3d x = a + (b - a) * (static_cast<double>(s) / n);
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const Eigen::Vector3d y = t0 + (t1 - t0) * (static_cast<double>(i) / n) + (t2 - t0) * (static_cast<double>(j) / n);
        best = std::min(best, (x - y).norm());
      }
  }
  return best;
}

TEST(CapsuleMesh, SegmentTriangleDistanceIsTheTrueMinimum) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int crossing = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Eigen::Vector3d t0(u(rng), u(rng), 0.2 * u(rng)), t1(u(rng), u(rng), 0.2 * u(rng)),
        t2(u(rng), u(rng), 0.2 * u(rng));
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    const double d = std::sqrt(detail::segment_triangle_distance_squared(a, b, t0, t1, t2));
    const double sampled = sampled_distance(a, b, t0, t1, t2, 40);
    // Never above a sampled pair, and close to the finest sampling (the
    // grid's spacing bounds the gap: 2/40 of the longest side, generously).
    ASSERT_LE(d, sampled + 1e-12) << "trial " << trial;
    const double side = std::max({(t1 - t0).norm(), (t2 - t1).norm(), (t0 - t2).norm(), (b - a).norm()});
    ASSERT_GE(d, sampled - side / 20.0) << "trial " << trial;
    crossing += d == 0.0;
    // The point version is the segment version with equal ends.
    ASSERT_NEAR(detail::point_triangle_distance_squared(a, t0, t1, t2),
                detail::segment_triangle_distance_squared(a, a, t0, t1, t2), 1e-12);
  }
  EXPECT_GT(crossing, 20);  // the crossing case is exercised
}

TEST(CapsuleMesh, DegenerateTrianglesAreTheirEdges) {
  const Eigen::Vector3d p(0.3, 0.4, 0.5);
  // Collinear corners, and all three equal.
  const Eigen::Vector3d t0(0, 0, 0), t1(1, 0, 0), t2(2, 0, 0);
  EXPECT_NEAR(detail::point_triangle_distance_squared(p, t0, t1, t2), 0.4 * 0.4 + 0.5 * 0.5, 1e-12);
  EXPECT_NEAR(detail::point_triangle_distance_squared(p, t1, t1, t1), (p - t1).squaredNorm(), 1e-12);
  EXPECT_NEAR(detail::segment_triangle_distance_squared(Eigen::Vector3d(0.5, -1, 0), Eigen::Vector3d(0.5, 1, 0), t0, t1, t2),
              0.0, 1e-12);
  EXPECT_TRUE(std::isfinite(detail::segment_triangle_distance_squared(p, p, t0, t0, t0)));
}

// A random point of the box grown by a fifth of its size on every side.
Eigen::Vector3d near_box(const Eigen::AlignedBox3d& box, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) p[k] = box.min()[k] + (box.max()[k] - box.min()[k]) * (1.4 * unit(rng) - 0.2);
  return p;
}

TEST(CapsuleMesh, TouchesAgreesWithBruteForceAndWithFcl) {
  // A sphere and a grid with a slot, so capsules meet convex, flat and
  // concave surface. The tree also gets zero-area faces along existing edges
  // (as scans have them): they change no distance. FCL gets the clean mesh,
  // since its GJK reports contacts that are not there with such faces.
  const TriMesh clean = concatenate(make_icosphere(3, 0.1), make_deep_hole());
  TriMesh mesh;
  {
    Faces f = clean.faces();
    const auto nf = static_cast<std::int32_t>(f.rows());
    f.conservativeResize(nf + 6, 3);
    for (int k = 0; k < 6; ++k) {
      const auto corner = clean.faces().row(17 * k);
      f.row(nf + k) << corner(0), corner(0), corner(1);
    }
    mesh = TriMesh(clean.vertices(), f);
  }
  const detail::CapsuleMesh tree(mesh);
  auto bvh = std::make_shared<fcl::BVHModel<fcl::RSSd>>();
  bvh->beginModel();
  for (std::int32_t f = 0; f < clean.num_faces(); ++f) {
    bvh->addTriangle(clean.vertex(clean.faces()(f, 0)), clean.vertex(clean.faces()(f, 1)),
                     clean.vertex(clean.faces()(f, 2)));
  }
  bvh->endModel();
  const fcl::CollisionObjectd surface(bvh, fcl::Transform3d::Identity());
  fcl::CollisionRequestd request;
  request.gjk_solver_type = fcl::GST_INDEP;

  const Eigen::AlignedBox3d box = mesh.bounding_box();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> radius(0.002, 0.03);
  int decided = 0, hits = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const Eigen::Vector3d a = near_box(box, rng);
    const Eigen::Vector3d b = a + 0.1 * (near_box(box, rng) - a);
    const double r = radius(rng);
    double brute = std::numeric_limits<double>::infinity();
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
      brute = std::min(brute, std::sqrt(detail::segment_triangle_distance_squared(
                                  a, b, mesh.vertex(mesh.faces()(f, 0)), mesh.vertex(mesh.faces()(f, 1)),
                                  mesh.vertex(mesh.faces()(f, 2)))));
    }
    // The tree prunes nothing it should not: the same answer as every triangle.
    ASSERT_EQ(tree.touches(a, b, r), brute < r) << "trial " << trial;
    ASSERT_NEAR(tree.distance(a, b, 1.0), std::min(brute, 1.0), 1e-15) << "trial " << trial;
    if (std::abs(brute - r) < 1e-6) continue;  // grazing: either answer is fine
    fcl::Transform3d t = fcl::Transform3d::Identity();
    t.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a).toRotationMatrix();
    t.translation() = 0.5 * (a + b);
    const fcl::CollisionObjectd capsule(std::make_shared<fcl::Capsuled>(r, (b - a).norm()), t);
    fcl::CollisionResultd result;
    fcl::collide(&capsule, &surface, request, result);
    EXPECT_EQ(result.isCollision(), brute < r) << "trial " << trial << " distance " << brute << " radius " << r;
    ++decided;
    hits += brute < r;
  }
  EXPECT_GT(decided, 1450);
  EXPECT_GT(hits, 150);
  EXPECT_LT(hits, decided - 150);
}

// FCL's view of the mesh, the oracle.
fcl::CollisionObjectd fcl_surface(const TriMesh& mesh) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::RSSd>>();
  bvh->beginModel();
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    bvh->addTriangle(mesh.vertex(mesh.faces()(f, 0)), mesh.vertex(mesh.faces()(f, 1)), mesh.vertex(mesh.faces()(f, 2)));
  }
  bvh->endModel();
  return fcl::CollisionObjectd(bvh, fcl::Transform3d::Identity());
}

// A sphere and a slotted grid, our tree over them and FCL's, for bodies of
// every shape near the surface.
class NearTheSurface : public ::testing::Test {
 protected:
  NearTheSurface() { request.gjk_solver_type = fcl::GST_INDEP; }
  const TriMesh mesh = concatenate(make_icosphere(2, 0.1), make_deep_hole());
  const detail::CapsuleMesh tree{mesh};
  const fcl::CollisionObjectd surface = fcl_surface(mesh);
  fcl::CollisionRequestd request;
  const Eigen::AlignedBox3d box = mesh.bounding_box();
};

// How far a point lies outside the flat-ended cylinder of axis a–b (< 0 inside).
double outside_cylinder(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
  const Eigen::Vector3d u = (b - a).normalized();
  const double s = (p - a).dot(u), length = (b - a).norm();
  const double rho = ((p - a) - s * u).norm();
  return std::max({rho - r, -s, s - length});
}

// The nozzle's exact test: the same answer as FCL's cylinder against the
// mesh, and as a dense sampling of every triangle, wherever the two are not
// within a hair of grazing.
TEST_F(NearTheSurface, TouchesCylinderAgreesWithFclAndWithSampling) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> radius(0.003, 0.03);
  int decided = 0, hits = 0, end_only = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Eigen::Vector3d a = near_box(box, rng);
    const Eigen::Vector3d b = a + 0.15 * (near_box(box, rng) - a);
    const double r = radius(rng);
    // The deepest sampled point of any triangle.
    double deepest = std::numeric_limits<double>::infinity();
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
      const Eigen::Vector3d t0 = mesh.vertex(mesh.faces()(f, 0)), t1 = mesh.vertex(mesh.faces()(f, 1)),
                            t2 = mesh.vertex(mesh.faces()(f, 2));
      constexpr int n = 24;
      for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j) {
          const Eigen::Vector3d y = t0 + (t1 - t0) * (static_cast<double>(i) / n) + (t2 - t0) * (static_cast<double>(j) / n);
          deepest = std::min(deepest, outside_cylinder(y, a, b, r));
        }
    }
    const bool exact = tree.touches_cylinder(a, b, r);
    // Sampling only finds what lies inside; a miss closer than the grid's spacing is no proof.
    if (deepest < -1e-4) {
      ASSERT_TRUE(exact) << "trial " << trial << ": a sampled point is " << -deepest << " m inside";
    } else if (deepest > 2e-3) {
      ASSERT_FALSE(exact) << "trial " << trial << ": every sampled point is " << deepest << " m outside or more";
    } else {
      continue;
    }
    fcl::Transform3d t = fcl::Transform3d::Identity();
    t.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a).toRotationMatrix();
    t.translation() = 0.5 * (a + b);
    const fcl::CollisionObjectd cylinder(std::make_shared<fcl::Cylinderd>(r, (b - a).norm()), t);
    fcl::CollisionResultd result;
    fcl::collide(&cylinder, &surface, request, result);
    EXPECT_EQ(result.isCollision(), exact) << "trial " << trial;
    ++decided;
    hits += exact;
    // The capsule of the same axis touches, the cylinder not: its round ends would have lied.
    end_only += tree.touches(a, b, r) && !exact;
  }
  EXPECT_GT(decided, 450);
  EXPECT_GT(hits, 100);
  EXPECT_LT(hits, decided - 100);
  EXPECT_GT(end_only, 5) << "cases where only the flat ends decide";
}

// The part against a box obstacle (the table, a fixture): the separating
// axis test against FCL's box and the mesh, on boxes of every orientation
// and shape near the surface; and a sampled triangle point inside the box is
// always found.
TEST_F(NearTheSurface, TouchesBoxAgreesWithFcl) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(0.0, 1.0), side(0.002, 0.08);
  int hits = 0, trials = 0;
  for (int trial = 0; trial < 800; ++trial) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::Quaterniond(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5).normalized().toRotationMatrix();
    pose.translation() = near_box(box, rng);
    const Eigen::Vector3d half(side(rng), side(rng), side(rng));
    const bool exact = tree.touches_box(pose, half);
    // A sampled point of some triangle strictly inside: it must say so.
    bool inside = false;
    const Eigen::Isometry3d to_box = pose.inverse();
    for (std::int32_t f = 0; f < mesh.num_faces() && !inside; ++f) {
      const Eigen::Vector3d t0 = mesh.vertex(mesh.faces()(f, 0)), t1 = mesh.vertex(mesh.faces()(f, 1)),
                            t2 = mesh.vertex(mesh.faces()(f, 2));
      constexpr int n = 12;
      for (int i = 0; i <= n && !inside; ++i)
        for (int j = 0; i + j <= n && !inside; ++j) {
          const Eigen::Vector3d y = to_box * (t0 + (t1 - t0) * (static_cast<double>(i) / n) + (t2 - t0) * (static_cast<double>(j) / n));
          inside = (y.cwiseAbs() - half).maxCoeff() < -1e-6;
        }
    }
    if (inside) {
      ASSERT_TRUE(exact) << "trial " << trial;
    }
    fcl::Transform3d t = fcl::Transform3d::Identity();
    t.linear() = pose.linear();
    t.translation() = pose.translation();
    const fcl::CollisionObjectd object(std::make_shared<fcl::Boxd>(2.0 * half), t);
    fcl::CollisionResultd result;
    fcl::collide(&object, &surface, request, result);
    EXPECT_EQ(result.isCollision(), exact) << "trial " << trial;
    hits += exact;
    ++trials;
  }
  EXPECT_GT(hits, 100);
  EXPECT_LT(hits, trials - 100);
}

TEST(CapsuleMesh, AnEmptyMeshTouchesNothing) {
  const detail::CapsuleMesh tree{TriMesh{}};
  EXPECT_FALSE(tree.touches(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 1.0));
  EXPECT_EQ(tree.distance(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 2.0), 2.0);
}

}  // namespace
}  // namespace coverpath
