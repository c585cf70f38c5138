#include "coverpath/view/candidate_rays.h"

#include "coverpath/core/exceptions.h"

#include <gtest/gtest.h>

#include <cmath>

namespace coverpath {
namespace {

void expect_feasible(const CandidateRays& rays, const CandidateRayOptions& o, bool from_lattice = true) {
  const double R = o.standoff_m;
  const double l = 2 * o.nozzle_radius_m * std::cos(std::atan(o.nozzle_radius_m / o.standoff_m));
  EXPECT_NEAR(rays.spacing_m, l, 1e-15);
  ASSERT_FALSE(rays.centres.empty());
  EXPECT_EQ(rays.centres.size(), rays.directions.size());
  EXPECT_NEAR((rays.centres[0] - Eigen::Vector3d(0, 0, R)).norm(), 0.0, 1e-15);  // c_1 at the pole
  for (std::size_t i = 0; i < rays.centres.size(); ++i) {
    const Eigen::Vector3d& c = rays.centres[i];
    EXPECT_NEAR(c.norm(), R, 1e-12);                                      // on the sphere
    EXPECT_GE(c.z(), R * std::cos(o.cap_angle_rad) - 1e-9 * R);           // eq. 12
    EXPECT_NEAR(rays.directions[i].norm(), 1.0, 1e-12);
    for (std::size_t j = i + 1; j < rays.centres.size(); ++j) {
      EXPECT_GE((c - rays.centres[j]).norm(), l - 1e-9 * R) << i << "," << j;  // eq. 13
    }
    if (i >= 2) {  // sorted by distance to c_1
      EXPECT_GE((c - rays.centres[0]).norm(), (rays.centres[i - 1] - rays.centres[0]).norm() - 1e-15);
    }
  }
  // Never more than the packing bound allows.
  const double rho = R * std::sin(o.cap_angle_rad);
  EXPECT_LE(static_cast<double>(rays.centres.size()), 0.9069 * std::pow(rho + 0.5 * l, 2) / std::pow(0.5 * l, 2));
  // From the feasible lattice start, SLSQP only pulls the set towards the pole.
  if (from_lattice && static_cast<std::int32_t>(rays.centres.size()) <= rays.lattice_count) {
    EXPECT_LE(rays.objective_m2, rays.start_objective_m2 * (1 + 1e-9) + 1e-18);
  }
}

TEST(CandidateRays, DefaultSetSatisfiesEveryConstraint) {
  const CandidateRayOptions o;
  const CandidateRays rays = candidate_rays(o);
  expect_feasible(rays, o);
  EXPECT_GT(rays.centres.size(), 20u);
  // "As many as fit" is at least the hexagonal lattice's count.
  EXPECT_GE(static_cast<std::int32_t>(rays.centres.size()), rays.lattice_count);
  // docs/view.md's figures for the defaults (r_s = 5 cm, r_c = 5·√2 mm,
  // φ = π/3): l = 14.0 mm, a lattice of 37 and N_c = 46, the packing bound's
  // floor (46.8).
  EXPECT_NEAR(rays.spacing_m, 0.0140, 5e-5);
  EXPECT_EQ(rays.lattice_count, 37);
  EXPECT_EQ(rays.centres.size(), 46u);
}

TEST(CandidateRays, GrowsWithTheCap) {
  std::size_t previous = 0;
  for (const double phi : {0.3, 0.6, 0.9, 1.2}) {
    const CandidateRayOptions o{.cap_angle_rad = phi};
    const CandidateRays rays = candidate_rays(o);
    expect_feasible(rays, o);
    EXPECT_GT(rays.centres.size(), previous) << "phi " << phi;
    previous = rays.centres.size();
  }
}

TEST(CandidateRays, GivenCountAndRefusals) {
  const CandidateRayOptions seven{.count = 7};
  const CandidateRays rays = candidate_rays(seven);
  EXPECT_EQ(rays.centres.size(), 7u);
  expect_feasible(rays, seven);
  EXPECT_THROW(candidate_rays({.cap_angle_rad = 0.2, .count = 200}), OptionError);
  EXPECT_THROW(candidate_rays({.cap_angle_rad = 1.6}), OptionError);
  EXPECT_THROW(candidate_rays({.standoff_m = 0.0}), OptionError);
}

}  // namespace
}  // namespace coverpath
