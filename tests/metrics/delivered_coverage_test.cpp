// Planned and delivered coverage: the three conditions one by one, on flat
// cases counted by hand, and the pipeline's figures against each other.
#include "coverpath/metrics/delivered_coverage.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/pipeline.h"
#include "coverpath/view/candidate_rays.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <random>

#include <cmath>

namespace coverpath {
namespace {

// A 4 cm square of 1 mm cells and one generator (cluster 0) at its centre
// whose "patch distances" are the Euclidean ones: on a plane they are the
// geodesic ones, so the faces within r_c can be counted directly.
struct FlatCase {
  TriMesh grid = test::make_grid(40, 0.04);
  Eigen::Vector3d centre{0.02, 0.02, 0.0};
  std::vector<std::vector<std::int32_t>> faces{1};
  std::vector<std::vector<float>> distances{1};
  explicit FlatCase(const TriMesh& mesh) : grid(mesh) {
    for (std::int32_t f = 0; f < grid.num_faces(); ++f) {
      faces[0].push_back(f);
      distances[0].push_back(static_cast<float>((grid.centroid(f) - centre).norm()));
    }
  }
  FlatCase() : FlatCase(test::make_grid(40, 0.04)) {}
  std::int32_t within(double r) const {
    std::int32_t n = 0;
    for (std::size_t k = 0; k < faces[0].size(); ++k) n += distances[0][k] <= r && grid.normal(faces[0][k]).z() > 0.5;
    return n;
  }
};

std::int32_t total(const std::vector<std::int32_t>& counts) {
  std::int32_t n = 0;
  for (const std::int32_t c : counts) n += c;
  return n;
}

TEST(DeliveredCoverage, AStraightShotBlowsTheDiscAroundItsAimPoint) {
  const FlatCase flat;
  const RayCaster caster(flat.grid);
  const double r = 0.005;
  const Shot down{0, flat.centre + Eigen::Vector3d(0, 0, 0.05), -Eigen::Vector3d::UnitZ()};
  const auto counts = delivered_counts(flat.grid, caster, flat.faces, flat.distances, std::span(&down, 1), {.radius_m = r});
  EXPECT_EQ(total(counts), flat.within(r));
  EXPECT_GT(flat.within(r), 150);  // about π (5 mm)² / 0.5 mm²
  for (std::int32_t f = 0; f < flat.grid.num_faces(); ++f) {
    EXPECT_EQ(counts[f], (flat.grid.centroid(f) - flat.centre).norm() <= r ? 1 : 0) << f;
  }
  // Two shots at the same aim point: every face of the disc twice.
  const Shot twice[2] = {down, down};
  EXPECT_EQ(total(delivered_counts(flat.grid, caster, flat.faces, flat.distances, twice, {.radius_m = r})),
            2 * flat.within(r));
}

TEST(DeliveredCoverage, AJetMoreThanThetaZeroOffTheNormalBlowsNothing) {
  const FlatCase flat;
  const RayCaster caster(flat.grid);
  for (const double tilt_deg : {59.0, 61.0}) {
    const double t = tilt_deg * M_PI / 180.0;
    const Eigen::Vector3d jet(std::sin(t), 0.0, -std::cos(t));
    const Shot shot{0, flat.centre - 0.05 * jet, jet};
    const auto counts =
        delivered_counts(flat.grid, caster, flat.faces, flat.distances, std::span(&shot, 1), {.radius_m = 0.005});
    EXPECT_EQ(total(counts), tilt_deg < 60.0 ? flat.within(0.005) : 0) << tilt_deg << "°";
  }
}

TEST(DeliveredCoverage, AnObstacleBetweenTipAndFaceBlocksTheJet) {
  // A 1 cm plate 2 cm above the square's centre, off to one side: it shades
  // the faces whose segment to the tip passes through it.
  TriMesh plate = test::make_grid(4, 0.01);
  plate = TriMesh(plate.vertices().rowwise() + Eigen::RowVector3d(0.02, 0.015, 0.02), plate.faces());
  const TriMesh scene = test::concatenate(test::make_grid(40, 0.04), plate);
  const FlatCase flat(scene);
  const RayCaster caster(flat.grid);
  const Eigen::Vector3d tip = flat.centre + Eigen::Vector3d(0, 0, 0.05);
  const Shot down{0, tip, -Eigen::Vector3d::UnitZ()};
  const double r = 0.005;
  const auto counts = delivered_counts(flat.grid, caster, flat.faces, flat.distances, std::span(&down, 1), {.radius_m = r});
  std::int32_t shaded = 0, blown = 0;
  for (std::int32_t f = 0; f < 3200; ++f) {  // the square's own faces
    const Eigen::Vector3d c = flat.grid.centroid(f);
    if ((c - flat.centre).norm() > r) continue;
    // Where the segment from the centroid to the tip crosses z = 2 cm.
    const Eigen::Vector3d at = c + (tip - c) * (0.02 / 0.05);
    const bool under = at.x() > 0.02 && at.x() < 0.03 && at.y() > 0.015 && at.y() < 0.025;
    const double margin = std::min({std::abs(at.x() - 0.02), std::abs(at.x() - 0.03), std::abs(at.y() - 0.015),
                                    std::abs(at.y() - 0.025)});
    if (margin < 1e-6) continue;  // grazing the plate's edge
    EXPECT_EQ(counts[f], under ? 0 : 1) << "face " << f;
    shaded += under;
    blown += counts[f];
  }
  EXPECT_GT(shaded, 20);
  EXPECT_GT(blown, 20);
}

TEST(DeliveredCoverage, AShotAtAClusterWithoutPatchIsABug) {
  const FlatCase flat;
  const RayCaster caster(flat.grid);
  const Shot stray{3, flat.centre, -Eigen::Vector3d::UnitZ()};
  EXPECT_THROW(delivered_counts(flat.grid, caster, flat.faces, flat.distances, std::span(&stray, 1)), Error);
}

// A blind square hole 1 cm wide and 8 cm deep (normals into the hole): from
// its walls no jet within 60° of the normal gets out (it meets the opposite
// wall within 2 cm), while its bottom sees straight up for the whole 5 cm
// standoff.
TEST(Unblowable, TheWallsOfADeepNarrowHoleButNotItsBottom) {
  const TriMesh hole = test::make_deep_hole();
  const RayCaster caster(hole);
  const CandidateRays candidates = candidate_rays();
  const auto out = unblowable_faces(hole, caster, candidates.directions, {0.05}, M_PI / 3, 1e-7);
  EXPECT_EQ(out, (std::vector<std::uint8_t>{0, 0, 1, 1, 1, 1, 1, 1, 1, 1}));
  // A standoff short enough to fit across the hole frees the walls too.
  const auto near = unblowable_faces(hole, caster, candidates.directions, {0.005}, M_PI / 3, 1e-7);
  EXPECT_EQ(near, std::vector<std::uint8_t>(10, 0));
  // An open plate has nothing unblowable.
  const TriMesh plate = test::make_grid(4, 0.04);
  EXPECT_EQ(unblowable_faces(plate, RayCaster(plate), candidates.directions, {0.05}, M_PI / 3, 1e-7),
            std::vector<std::uint8_t>(32, 0));
}

TEST(Unblowable, CapDirectionsCoverTheCapEvenlyPoleFirst) {
  const double cap = M_PI / 3;
  const auto dirs = cap_directions(cap, kUnblowableDirections);
  ASSERT_EQ(dirs.size(), static_cast<std::size_t>(kUnblowableDirections));
  EXPECT_EQ(dirs.front(), Eigen::Vector3d::UnitZ());
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    EXPECT_NEAR(dirs[k].norm(), 1.0, 1e-12);
    EXPECT_GE(dirs[k].z(), std::cos(cap) - 1e-12);
    if (k > 0) {
      EXPECT_LE(dirs[k].z(), dirs[k - 1].z());  // by angle from the pole
    }
  }
  // Every direction of the cap has a sample near it: within 1.5 times the
  // spacing of an even spread (the cap's solid angle shared out).
  const double spacing = std::sqrt(2.0 * M_PI * (1.0 - std::cos(cap)) / kUnblowableDirections);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const double z = 1.0 - (1.0 - std::cos(cap)) * u(rng), phi = 2.0 * M_PI * u(rng);
    const Eigen::Vector3d d(std::sqrt(1.0 - z * z) * std::cos(phi), std::sqrt(1.0 - z * z) * std::sin(phi), z);
    double nearest = M_PI;
    for (const Eigen::Vector3d& e : dirs) nearest = std::min(nearest, std::acos(std::clamp(d.dot(e), -1.0, 1.0)));
    ASSERT_LE(nearest, 1.5 * spacing) << "trial " << trial;
  }
  EXPECT_TRUE(cap_directions(cap, 0).empty());
}

TEST(Unblowable, EachBlowableFaceGetsAJetThatReachesIt) {
  const TriMesh hole = test::make_deep_hole();
  const RayCaster caster(hole);
  const double theta0 = M_PI / 3;
  // At 5 cm alone the walls of the 1 cm hole are unblowable; a nozzle that
  // may come down to 5 mm reaches them, at a standoff that fits across.
  Nozzle nozzle;
  nozzle.min_standoff_m = 0.005;
  const std::vector<double> ladder = nozzle.standoffs();
  ASSERT_EQ(ladder.size(), static_cast<std::size_t>(Nozzle::kStandoffSteps + 1));
  EXPECT_EQ(ladder.front(), nozzle.standoff_m);
  EXPECT_EQ(ladder.back(), nozzle.min_standoff_m);
  for (const auto& [standoffs, walls_blowable] :
       {std::pair{std::vector<double>{0.05}, false}, std::pair{ladder, true}}) {
    std::vector<ClearJet> jets;
    const auto out = unblowable_faces(hole, caster, cap_directions(theta0, kUnblowableDirections), standoffs, theta0,
                                      1e-7, &jets);
    ASSERT_EQ(jets.size(), out.size());
    for (std::int32_t f = 0; f < hole.num_faces(); ++f) {
      const bool wall = f >= 2;
      EXPECT_EQ(out[f], wall && !walls_blowable ? 1 : 0) << "face " << f;
      if (out[f]) {
        EXPECT_EQ(jets[f].direction, Eigen::Vector3d::Zero());
        continue;
      }
      EXPECT_NEAR(jets[f].direction.norm(), 1.0, 1e-12);
      EXPECT_GE(jets[f].direction.dot(hole.normal(f)), std::cos(theta0) - 1e-12);
      EXPECT_FALSE(caster.occluded(hole.centroid(f) + 1e-7 * hole.normal(f), jets[f].direction, 0.0,
                                   jets[f].standoff_m));
      // The longest standoff that is clear: the bottom keeps r_s, a wall
      // comes closer than the hole is wide.
      if (wall) {
        EXPECT_LT(jets[f].standoff_m, 0.02);
      } else {
        EXPECT_EQ(jets[f].standoff_m, 0.05);
      }
    }
  }
}

// The pipeline on a ball the arm reaches all round: planned ≤ coverage (the
// planned figure adds two conditions), delivered ≤ planned wherever the arm
// keeps the planned ray, and a face the program blows is blown by the plan
// or by a ray the robot corrected.
TEST(DeliveredCoverage, PipelineFiguresAreOrderedAsTheirConditions) {
  test::TempDir dir;
  test::write_stl_binary(dir / "ball.stl", test::make_icosphere(3, 0.03));
  PlanOptions options;
  options.read.units = Units::kMetres;
  options.segment.num_clusters = 40;
  const PlanResult result = run_plan(dir / "ball.stl", options);
  ASSERT_TRUE(result.coverage && result.planned_coverage && result.delivered_coverage);
  const TriMesh& mesh = result.input.mesh;
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    EXPECT_LE(result.planned_counts[f], result.coverage_counts[f]) << f;
  }
  EXPECT_LE(result.planned_coverage->coverage_pct, result.coverage->coverage_pct);
  const RayCaster caster(mesh);
  const DeliveryOptions delivery{.radius_m = options.nozzle.radius_m, .offset_m = 1e-6 * mesh.diagonal()};
  auto counts = [&](const std::vector<Shot>& shots) {
    return delivered_counts(mesh, caster, result.discs->faces, result.discs->distances, shots, delivery);
  };
  // The plan's figure is every viewpoint on its planned ray; the program's
  // is the executed ones on the rays the arm uses.
  std::vector<Shot> planned, executed, kept_ray;
  for (const Viewpoint& v : result.view->viewpoints) planned.push_back({v.cluster, v.position, v.direction});
  for (const std::int32_t c : result.robot->order) {
    const Viewpoint& v = result.view->viewpoints[static_cast<std::size_t>(c)];
    const RobotViewpoint& r = result.robot->viewpoints[static_cast<std::size_t>(c)];
    executed.push_back({c, r.chosen_position, r.chosen_direction});
    if ((r.chosen_direction - v.direction).norm() < 1e-12) kept_ray.push_back(executed.back());
  }
  EXPECT_EQ(counts(planned), result.planned_counts);
  EXPECT_EQ(counts(executed), result.delivered_counts);
  // Executed on their planned rays, viewpoints blow a subset of what the plan
  // blows, face by face.
  ASSERT_GT(kept_ray.size(), 10u);
  ASSERT_LT(kept_ray.size(), executed.size());  // and some rays were corrected by the arm
  const auto subset = counts(kept_ray);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) EXPECT_LE(subset[f], result.planned_counts[f]) << f;
  EXPECT_GT(result.delivered_coverage->coverage_pct, 0.0);
  EXPECT_EQ(result.delivered_coverage->viewpoints, static_cast<std::int64_t>(result.robot->order.size()));
}

}  // namespace
}  // namespace coverpath
