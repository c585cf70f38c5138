#include "coverpath/view/viewpoints.h"

#include "coverpath/io/read_mesh.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

namespace coverpath {
namespace {

// A floor grid on [-5, 5] cm² at z = 0 and a roof at z = 2 cm over x <= 1 cm.
TriMesh overhang() {
  TriMesh floor = test::make_grid(10, 0.1);
  floor = TriMesh(floor.vertices().rowwise() - Eigen::RowVector3d(0.05, 0.05, 0), floor.faces());
  Vertices v(4, 3);
  v << -0.05, -0.05, 0.02, 0.01, -0.05, 0.02, 0.01, 0.05, 0.02, -0.05, 0.05, 0.02;
  Faces f(2, 3);
  f << 0, 2, 1, 0, 3, 2;  // facing down
  return test::concatenate(floor, TriMesh(v, f));
}

TEST(Viewpoints, FrameHasTheGivenZ) {
  for (const Eigen::Vector3d& z : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 2, -3), Eigen::Vector3d(-1, 0, 0)}) {
    const Eigen::Matrix3d r = frame_with_z(z);
    EXPECT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    EXPECT_NEAR((r.col(2) - z.normalized()).norm(), 0.0, 1e-12);
  }
}

TEST(Viewpoints, EverySphereViewpointIsClearAndWellFormed) {
  const TriMesh sphere = test::make_icosphere(4, 0.05);
  const Segmentation seg = segment_ccvt(sphere, {.num_clusters = 50});
  const ViewOptions options;
  const ViewResult r = plan_viewpoints(sphere, seg, options);
  ASSERT_EQ(r.viewpoints.size(), 50u);
  EXPECT_EQ(r.clear, 50);
  for (const Viewpoint& v : r.viewpoints) {
    EXPECT_EQ(v.status, ViewStatus::kClear);
    EXPECT_NEAR((v.position - v.surface_point).norm(), options.standoff_m, 1e-12);
    EXPECT_NEAR(v.orientation.norm(), 1.0, 1e-12);
    const Eigen::Vector3d tool_z = v.orientation.toRotationMatrix().col(2);
    EXPECT_NEAR((tool_z + v.normal).norm(), 0.0, 1e-9);  // tool z = -n
    EXPECT_NEAR((v.direction + v.normal).norm(), 0.0, 1e-12);
  }
}

TEST(Viewpoints, UnderAnOverhangTheRayIsCorrected) {
  const TriMesh mesh = overhang();
  const RayCaster caster(mesh);
  const CandidateRays candidates = candidate_rays();
  // Generator at the origin under the roof, aiming straight up.
  const ViewRay r = check_view(caster, candidates, {0, 0, 0}, {0, 0, 1}, {0, 0, 1}, 0.05, 1e-7);
  ASSERT_EQ(r.status, ViewStatus::kCorrected);
  EXPECT_GT(r.angle_rad, 0.4);   // must lean past the roof's edge: tan θ > 0.5
  EXPECT_LE(r.angle_rad, M_PI / 3 + 1e-9);
  EXPECT_FALSE(caster.occluded(Eigen::Vector3d(0, 0, 1e-7), r.ray, 0.0, 0.05));
  // Beside the roof, the straight ray is clear.
  EXPECT_EQ(check_view(caster, candidates, {0.03, 0, 0}, {0, 0, 1}, {0, 0, 1}, 0.05, 1e-7).status, ViewStatus::kClear);
}

TEST(Viewpoints, InsideAClosedCavityTheRayIsOccluded) {
  const TriMesh box = test::make_cube(0.02);  // a 2 cm sealed cavity
  const RayCaster caster(box);
  const ViewRay r = check_view(caster, candidate_rays(), {0.01, 0.01, 0.0}, {0, 0, 1}, {0, 0, 1}, 0.05, 1e-7);
  EXPECT_EQ(r.status, ViewStatus::kOccluded);
}

}  // namespace
}  // namespace coverpath
