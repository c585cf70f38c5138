#pragma once
//! \file candidate_rays.h
//! The set of candidate nozzle rays around a generator (paper, appendix,
//! eq. 10–14): N_c circle centres c_k of radius r_c on the sphere of radius r_s,
//! c_1 at the pole (the original ray), pairwise at least l apart, inside the
//! cap of elevation angle φ, as close to the pole as they can be.

#include "coverpath/core/nozzle.h"
#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace coverpath {

struct CandidateRayOptions {
  double standoff_m = Nozzle::kDefaultStandoff;                         //!< r_s, the sphere's radius (m)
  double nozzle_radius_m = Nozzle::kDefaultRadius;  //!< r_c (m)
  double cap_angle_rad = 1.0471975511965976;       //!< φ, eq. 12 (default π/3, the robot's θ_r); < π/2
  std::int32_t count = 0;                           //!< N_c; 0: the largest that fits
};

struct CandidateRays {
  //! c_k on the sphere (m), in a frame whose +z is the original ray; c_1 =
  //! (0, 0, r_s) first, then by increasing distance to c_1 (the paper's order).
  std::vector<Eigen::Vector3d> centres;
  std::vector<Eigen::Vector3d> directions;  //!< c_k / r_s, unit
  double spacing_m = 0.0;                   //!< l = 2 r_c cos(atan(r_c / r_s)), eq. 14
  double objective_m2 = 0.0;                //!< Σ x_k² + y_k², eq. 10, at the solution
  double start_objective_m2 = 0.0;          //!< the same for the hexagonal start
  double max_violation_m = 0.0;             //!< worst spacing or cap shortfall (≤ 1e-9 r_s when feasible)
  int nlopt_result = 0;                     //!< NLopt's return code of the final solve
  std::int32_t lattice_count = 0;           //!< points of the hexagonal lattice of spacing l in the cap
};

//! Solves eq. 10–13 with NLopt's SLSQP from a hexagonal-lattice start. With
//! count = 0, N_c is the largest count SLSQP makes feasible, searched between
//! the hexagonal lattice's count (always feasible) and the packing bound
//! 0.9069 (ρ + l/2)² / (l/2)² (nothing larger fits): the bound itself first,
//! then by bisection. It is the true maximum whenever the bound is reached.
//! Depends only on (r_s, r_c, φ, count): compute it once per run. Throws
//! OptionError for a non-positive radius, φ outside (0, π/2), or a count that
//! cannot fit.
CandidateRays candidate_rays(const CandidateRayOptions& options = {});

}  // namespace coverpath
