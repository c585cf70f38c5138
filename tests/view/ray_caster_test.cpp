#include "coverpath/view/ray_caster.h"

#include "coverpath/io/read_mesh.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

// Möller–Trumbore over every face: the oracle Embree must agree with.
RayHit brute_force(const TriMesh& mesh, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  RayHit best;
  best.distance = std::numeric_limits<double>::infinity();
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertex(mesh.faces()(f, 0)), b = mesh.vertex(mesh.faces()(f, 1)),
                          c = mesh.vertex(mesh.faces()(f, 2));
    const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-300) continue;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const double t = e2.dot(q) / det;
    if (t > 0 && t < best.distance) {
      best = {true, t, f};
    }
  }
  if (!best.hit) best.distance = 0;
  return best;
}

void compare_random_rays(const TriMesh& mesh, int rays, std::uint64_t seed) {
  const RayCaster caster(mesh);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d centre = mesh.bounding_box().center();
  const double scale = mesh.diagonal();
  int agree = 0, hits = 0;
  for (int i = 0; i < rays; ++i) {
    const Eigen::Vector3d o = centre + 0.6 * scale * Eigen::Vector3d(n(rng), n(rng), n(rng));
    // Aim at a random face, a little off its centroid, so most rays hit
    // and some graze edges or miss.
    const auto f = static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(mesh.num_faces()));
    const Eigen::Vector3d target = mesh.centroid(f) + 0.02 * scale * Eigen::Vector3d(n(rng), n(rng), n(rng));
    const Eigen::Vector3d d = (target - o).normalized();
    const RayHit e = caster.first_hit(o, d), b = brute_force(mesh, o, d);
    hits += b.hit;
    // Single precision: allow disagreement only within a hair of an edge,
    // which shows up as a distance mismatch below 1e-5 of the scale.
    if (e.hit == b.hit && (!e.hit || std::abs(e.distance - b.distance) < 1e-5 * scale)) ++agree;
    EXPECT_EQ(caster.occluded(o, d, 0.0, 1e30), e.hit);
  }
  EXPECT_GE(agree, rays - 1) << "of " << rays;
  EXPECT_GT(hits, rays / 3);
}

TEST(RayCaster, AgreesWithBruteForce) {
  compare_random_rays(test::make_icosphere(3, 0.05), 400, 1);
  compare_random_rays(test::make_cube(0.1), 400, 2);
  compare_random_rays(test::concatenate(test::make_icosphere(2, 0.02), test::make_cube(0.03)), 400, 3);
}

TEST(RayCaster, AgreesWithBruteForceOnCatalogueMeshes) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  for (const char* name : {"tiny_knight.ply", "tiny_m3_hex_nut.stl", "tiny_elephant_with_holes.ply"}) {
    SCOPED_TRACE(name);
    compare_random_rays(read_mesh(dir / name).mesh, 200, 4);
  }
}

TEST(RayCaster, SegmentsThroughAndPastASphere) {
  const TriMesh sphere = test::make_icosphere(3, 1.0);
  const RayCaster caster(sphere);
  std::vector<Segment> segments = {
      {{-2, 0, 0}, {2, 0, 0}},       // through the sphere
      {{-2, 1.5, 0}, {2, 1.5, 0}},   // beside it
      {{0, 0, 0}, {0, 0, 0.5}},      // inside, short of the surface
      {{0, 0, 0}, {0, 0, 2}},        // from inside out
  };
  const auto blocked = caster.occluded(segments);
  EXPECT_EQ(blocked, (std::vector<std::uint8_t>{1, 0, 0, 1}));
  // A segment that ends on the surface is clear once the end gap excludes the end.
  const Segment to_surface{{0, 0, 2}, {0, 0, 0.999}};
  EXPECT_EQ(caster.occluded(std::span(&to_surface, 1), 0.01)[0], 0);
  const RayHit hit = caster.first_hit({0, 0, 3}, {0, 0, -1});
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.distance, 2.0, 0.02);  // the icosphere's pole vertex lies on the unit sphere
}

}  // namespace
}  // namespace coverpath
