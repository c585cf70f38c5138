#pragma once
// The convex hull of a point set: our quickhull, with CGAL's exact
// orientation predicate (its LGPL kernel) in one translation unit.

#include <Eigen/Geometry>

#include <array>
#include <vector>

namespace coverpath::detail {

// Its triangles, each counter-clockwise seen from outside; empty when the
// points span no volume (all coplanar, or fewer than four).
std::vector<std::array<Eigen::Vector3d, 3>> convex_hull_triangles(const std::vector<Eigen::Vector3d>& points);

}  // namespace coverpath::detail
