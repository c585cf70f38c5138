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
    // Clusters span ~17° of a 5 cm ball; a tip 5 cm out sees 60° around.
    EXPECT_GT(v.jet_visibility, 0.999);
    EXPECT_LE(v.jet_visibility, 1.0);
  }
  EXPECT_GT(r.jet_visibility_min, 0.999);
  EXPECT_EQ(r.face_seen.size(), static_cast<std::size_t>(sphere.num_faces()));
  EXPECT_EQ(r.rays_cast, 50 + sphere.num_faces());
}

TEST(Viewpoints, JetVisibilityFollowsTheRoofsShadow) {
  // One cluster, the tip above the roof and to its right: a floor face is seen
  // when the line from its centroid to the tip passes the roof's edge x = 1 cm
  // at z = 2 cm, i.e. when 0.6·x + 0.016 > 0.01 (x > -1 cm); the roof faces
  // down and is never seen.
  const TriMesh mesh = overhang();
  const RayCaster caster(mesh);
  Viewpoint v;
  v.position = {0.04, 0.0, 0.05};
  const std::vector<std::int32_t> one(static_cast<std::size_t>(mesh.num_faces()), 0);
  const std::vector<std::uint8_t> seen = faces_seen(mesh, caster, one, std::span(&v, 1), 1e-7);
  const std::int32_t floor_faces = mesh.num_faces() - 2;
  std::int32_t count = 0;
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    const bool expected = f < floor_faces && mesh.centroid(f).x() > -0.01;
    EXPECT_EQ(seen[f] != 0, expected) << "face " << f << " at x " << mesh.centroid(f).x();
    count += seen[f];
  }
  EXPECT_EQ(count, 2 * 10 * 6);  // columns x in [-1, 5] cm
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

// The pipeline measures a plan several times on one BVH and candidate set:
// the same viewpoints as a run that builds its own, clear, corrected and
// occluded ones alike.
TEST(Viewpoints, ABvhAndCandidatesBuiltBeforeGiveTheSameViewpoints) {
  const TriMesh ball = test::make_icosphere(2, 0.005);
  const TriMesh mesh = test::concatenate(  // a ball under the roof, clear of the floor
      overhang(), TriMesh(ball.vertices().rowwise() + Eigen::RowVector3d(-0.02, 0.0, 0.008), ball.faces()));
  const Segmentation seg = segment_ccvt(mesh, {.num_clusters = 30});
  const ViewOptions options;
  const ViewResult own = plan_viewpoints(mesh, seg, options);
  ASSERT_GT(own.corrected, 0);
  const RayCaster caster(mesh);
  const CandidateRays candidates = candidate_rays_for(options);
  for (const CandidateRays* given : {&candidates, static_cast<const CandidateRays*>(nullptr)}) {
    const ViewResult reused = plan_viewpoints(mesh, seg, options, caster, given);
    ASSERT_EQ(reused.viewpoints.size(), own.viewpoints.size());
    EXPECT_EQ(reused.candidates.directions, own.candidates.directions);
    for (std::size_t i = 0; i < own.viewpoints.size(); ++i) {
      const Viewpoint &a = own.viewpoints[i], &b = reused.viewpoints[i];
      EXPECT_EQ(a.status, b.status) << i;
      EXPECT_EQ(a.position, b.position) << i;
      EXPECT_EQ(a.direction, b.direction) << i;
      EXPECT_EQ(a.jet_visibility, b.jet_visibility) << i;
    }
    EXPECT_EQ(reused.face_seen, own.face_seen);
    EXPECT_EQ(reused.rays_cast, own.rays_cast);
  }
}

TEST(Viewpoints, InsideAClosedCavityTheRayIsOccluded) {
  const TriMesh box = test::make_cube(0.02);  // a 2 cm sealed cavity
  const RayCaster caster(box);
  const ViewRay r = check_view(caster, candidate_rays(), {0.01, 0.01, 0.0}, {0, 0, 1}, {0, 0, 1}, 0.05, 1e-7);
  EXPECT_EQ(r.status, ViewStatus::kOccluded);
}

TEST(Viewpoints, AtTheBottomOfADeepNarrowHoleTheRayIsOccluded) {
  const TriMesh hole = test::make_deep_hole();
  for (std::int32_t f = 2; f < 10; ++f) {  // the fixture's walls face inwards
    EXPECT_GT(hole.normal(f).dot(Eigen::Vector3d(0.005, 0.005, 0.04) - hole.centroid(f)), 0.0) << f;
  }
  const RayCaster caster(hole);
  const CandidateRays candidates = candidate_rays();
  // On the x = 0 wall, 5 mm above the bottom, aiming across the hole: leaving
  // it would take a ray 85° from the wall normal, past the cap's 60°.
  const ViewRay r = check_view(caster, candidates, {0.0, 0.005, 0.005}, {1, 0, 0}, {1, 0, 0}, 0.05, 1e-7);
  EXPECT_EQ(r.status, ViewStatus::kOccluded);
  // Whereas at the mouth the same wall sees out with a tilted candidate.
  const ViewRay mouth = check_view(caster, candidates, {0.0, 0.005, 0.0795}, {1, 0, 0}, {1, 0, 0}, 0.05, 1e-7);
  EXPECT_EQ(mouth.status, ViewStatus::kCorrected);
  EXPECT_GT(mouth.ray.z(), 0.0);
}

}  // namespace
}  // namespace coverpath
