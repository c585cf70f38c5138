#pragma once
//! \file nozzle.h
//! The nozzle every stage plans for, in one place: its footprint radius r_c,
//! its standoff r_s and the largest usable angle θ0 between the jet and a
//! face's normal (paper §III), and what follows from them: σe = π r_c², the
//! number of clusters m = A/σe, and the covering bound. Each stage's options
//! default to these numbers; the pipeline hands one Nozzle to every stage, so
//! RSD, coverage and m cannot disagree.

#include <numbers>

namespace coverpath {

struct Nozzle {
  static constexpr double kDefaultRadius = 0.005 * std::numbers::sqrt2;  //!< r_c = 5·√2 mm
  static constexpr double kDefaultStandoff = 0.05;                       //!< r_s = 5 cm
  static constexpr double kDefaultMaxAngle = std::numbers::pi / 3.0;     //!< θ0 = 60°
  //! Discs per disc area of the hexagonal covering of a plane, 2π/(3√3).
  static constexpr double kCoveringDensity = 2.0 * std::numbers::pi / (3.0 * std::numbers::sqrt3);

  double radius_m = kDefaultRadius;
  double standoff_m = kDefaultStandoff;
  double max_angle_rad = kDefaultMaxAngle;

  //! σe = π r_c², the area one shot cleans (m²).
  constexpr double footprint_m2() const { return std::numbers::pi * radius_m * radius_m; }
  //! The fewest shots that could cover `area_m2` (the hexagonal covering).
  constexpr double covering_bound(double area_m2) const { return kCoveringDensity * area_m2 / footprint_m2(); }
};

}  // namespace coverpath
