#pragma once
//! \file geodesic_path.h
//! A shortest path on the surface, as the geodesic kernels return it.

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace coverpath {

//! A shortest path on the surface, from the source to a target.
struct GeodesicPath {
  std::vector<Eigen::Vector3d> points;  //!< source first, target last (m)
  std::vector<std::int32_t> faces;      //!< per point, a mesh face it lies on
  double length = 0.0;                  //!< sum of segment lengths (m)
};

}  // namespace coverpath
