#pragma once
//! \file nozzle.h
//! The nozzle every stage plans for, in one place: its footprint radius r_c,
//! its standoff r_s and the largest usable angle θ0 between the jet and a
//! face's normal (paper §III), and what follows from them: σe = π r_c², the
//! number of clusters m = A/σe, and the covering bound. Each stage's options
//! default to these numbers; the pipeline hands one Nozzle to every stage, so
//! RSD, coverage and m cannot disagree.

#include <cmath>
#include <numbers>
#include <vector>

namespace coverpath {

struct Nozzle {
  static constexpr double kDefaultRadius = 0.005 * std::numbers::sqrt2;  //!< r_c = 5·√2 mm
  static constexpr double kDefaultStandoff = 0.05;                       //!< r_s = 5 cm
  static constexpr double kDefaultMaxAngle = std::numbers::pi / 3.0;     //!< θ0 = 60°
  static constexpr double kDefaultMinStandoff = 0.02;                    //!< 2 cm
  //! Standoffs a jet is tried at where r_s is blocked: r_s, then down to
  //! the shortest in this many equal ratios.
  static constexpr int kStandoffSteps = 3;
  //! Discs per disc area of the hexagonal covering of a plane, 2π/(3√3).
  static constexpr double kCoveringDensity = 2.0 * std::numbers::pi / (3.0 * std::numbers::sqrt3);

  double radius_m = kDefaultRadius;
  double standoff_m = kDefaultStandoff;
  double max_angle_rad = kDefaultMaxAngle;
  //! The shortest standoff the nozzle may work at. Where every jet at r_s
  //! is blocked (the wall of a bore narrower than r_s, the floor of a deep
  //! pocket), a shot may come closer, down to this; its footprint shrinks
  //! with it (radius_at). Equal to r_s: one standoff only.
  double min_standoff_m = kDefaultMinStandoff;

  //! σe = π r_c², the area one shot cleans (m²).
  constexpr double footprint_m2() const { return std::numbers::pi * radius_m * radius_m; }
  //! The fewest shots that could cover `area_m2` (the hexagonal covering).
  constexpr double covering_bound(double area_m2) const { return kCoveringDensity * area_m2 / footprint_m2(); }
  //! The footprint radius at standoff s: the jet is a cone, r_c at r_s.
  constexpr double radius_at(double standoff) const { return radius_m * standoff / standoff_m; }
  //! The standoffs a shot is tried at, longest first: r_s, then
  //! kStandoffSteps equal ratios down to min_standoff_m (r_s alone when
  //! that is not shorter).
  std::vector<double> standoffs() const {
    std::vector<double> out{standoff_m};
    if (!(min_standoff_m < standoff_m) || !(min_standoff_m > 0.0)) return out;
    const double ratio = std::pow(min_standoff_m / standoff_m, 1.0 / kStandoffSteps);
    for (int k = 1; k < kStandoffSteps; ++k) out.push_back(out.back() * ratio);
    out.push_back(min_standoff_m);
    return out;
  }
};

}  // namespace coverpath
