#include "convex_hull.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <cmath>
#include <utility>

namespace coverpath::detail {

std::vector<std::array<Eigen::Vector3d, 3>> convex_hull_triangles(const std::vector<Eigen::Vector3d>& points) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  std::vector<std::array<Eigen::Vector3d, 3>> out;
  if (points.size() < 4) return out;
  std::vector<Point> input;
  input.reserve(points.size());
  for (const Eigen::Vector3d& p : points) input.emplace_back(p.x(), p.y(), p.z());
  // A volume at all: the farthest point from the first, from their line,
  // and from the plane of the three.
  auto farthest = [&](auto&& distance) {
    std::size_t best = 0;
    double d_best = -1.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double d = distance(points[i]);
      if (d > d_best) {
        d_best = d;
        best = i;
      }
    }
    return std::pair{best, d_best};
  };
  const Eigen::Vector3d& a = points[0];
  const auto [ib, span] = farthest([&](const Eigen::Vector3d& p) { return (p - a).norm(); });
  if (!(span > 0.0)) return out;
  const Eigen::Vector3d axis = (points[ib] - a) / span;
  const auto [ic, width] = farthest([&](const Eigen::Vector3d& p) { return (p - a).cross(axis).norm(); });
  if (!(width > 1e-9 * span)) return out;
  const Eigen::Vector3d normal = (points[ib] - a).cross(points[ic] - a).normalized();
  const auto [id, depth] = farthest([&](const Eigen::Vector3d& p) { return std::abs((p - a).dot(normal)); });
  if (!(depth > 1e-9 * span)) return out;
  CGAL::Surface_mesh<Point> hull;
  CGAL::convex_hull_3(input.begin(), input.end(), hull);
  if (hull.number_of_faces() < 4) return out;
  for (const auto f : hull.faces()) {
    std::array<Eigen::Vector3d, 3> t;
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(hull.halfedge(f), hull)) {
      if (k == 3) break;
      const Point& p = hull.point(v);
      t[static_cast<std::size_t>(k++)] = Eigen::Vector3d(p.x(), p.y(), p.z());
    }
    if (k == 3) out.push_back(t);
  }
  return out;
}

}  // namespace coverpath::detail
