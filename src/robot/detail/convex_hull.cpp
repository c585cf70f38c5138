// The convex hull by quickhull, ours: CGAL's Convex_hull_3 and Surface_mesh
// are GPL-3, which the library must not link. Only CGAL's exact orientation
// predicate (the LGPL kernel) is used, so that no point that lies outside by
// less than rounding is taken for inside, or the other way round.

#include "convex_hull.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>

namespace coverpath::detail {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;

struct HullFace {
  std::int32_t v[3];                 // counter-clockwise seen from outside
  std::vector<std::int32_t> outside;  // points strictly above it, not yet on the hull
  bool alive = true;
};

}  // namespace

std::vector<std::array<Eigen::Vector3d, 3>> convex_hull_triangles(const std::vector<Eigen::Vector3d>& points) {
  std::vector<std::array<Eigen::Vector3d, 3>> out;
  if (points.size() < 4) return out;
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
  const Eigen::Vector3d& first = points[0];
  const auto [ib, span] = farthest([&](const Eigen::Vector3d& p) { return (p - first).norm(); });
  if (!(span > 0.0)) return out;
  const Eigen::Vector3d axis = (points[ib] - first) / span;
  const auto [ic, width] = farthest([&](const Eigen::Vector3d& p) { return (p - first).cross(axis).norm(); });
  if (!(width > 1e-9 * span)) return out;
  const Eigen::Vector3d normal = (points[ib] - first).cross(points[ic] - first).normalized();
  const auto [id, depth] = farthest([&](const Eigen::Vector3d& p) { return std::abs((p - first).dot(normal)); });
  if (!(depth > 1e-9 * span)) return out;

  std::vector<Point> p;
  p.reserve(points.size());
  for (const Eigen::Vector3d& q : points) p.emplace_back(q.x(), q.y(), q.z());
  auto above = [&](const HullFace& f, std::int32_t q) {
    return CGAL::orientation(p[f.v[0]], p[f.v[1]], p[f.v[2]], p[q]) == CGAL::POSITIVE;
  };
  auto height = [&](const HullFace& f, std::int32_t q) {  // unnormalised, for choosing the farthest only
    const Eigen::Vector3d a = points[f.v[0]];
    return (points[f.v[1]] - a).cross(points[f.v[2]] - a).dot(points[q] - a);
  };
  std::vector<HullFace> faces;
  // Directed edge (u, v) → the face that runs it; the face across is the one running (v, u).
  std::unordered_map<std::uint64_t, std::int32_t> edge_face;
  auto key = [](std::int32_t u, std::int32_t v) { return (static_cast<std::uint64_t>(u) << 32) | static_cast<std::uint32_t>(v); };
  auto add_face = [&](std::int32_t a, std::int32_t b, std::int32_t c) {
    const auto f = static_cast<std::int32_t>(faces.size());
    faces.push_back({{a, b, c}, {}, true});
    for (int k = 0; k < 3; ++k) edge_face[key(faces.back().v[k], faces.back().v[(k + 1) % 3])] = f;
    return f;
  };
  // The first tetrahedron, its base turned away from the fourth corner.
  auto a = static_cast<std::int32_t>(0), b = static_cast<std::int32_t>(ib), c = static_cast<std::int32_t>(ic),
       d = static_cast<std::int32_t>(id);
  if (CGAL::orientation(p[a], p[b], p[c], p[d]) == CGAL::POSITIVE) std::swap(b, c);
  const std::int32_t base[4] = {add_face(a, b, c), add_face(b, a, d), add_face(c, b, d), add_face(a, c, d)};
  // Each other point to the first face it lies above; inside the tetrahedron, it is done with.
  auto assign = [&](std::int32_t q, const std::int32_t* candidates, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
      if (above(faces[static_cast<std::size_t>(candidates[k])], q)) {
        faces[static_cast<std::size_t>(candidates[k])].outside.push_back(q);
        return;
      }
    }
  };
  for (std::int32_t q = 0; q < static_cast<std::int32_t>(points.size()); ++q) {
    if (q != a && q != b && q != c && q != d) assign(q, base, 4);
  }
  std::vector<std::int32_t> visible, horizon_from, horizon_to, stack, loose, created;
  std::vector<std::uint8_t> seen;
  for (std::size_t next = 0; next < faces.size(); ++next) {
    if (!faces[next].alive || faces[next].outside.empty()) continue;
    // The eye: the point farthest above this face.
    const HullFace& start = faces[next];
    std::int32_t eye = start.outside.front();
    double best = height(start, eye);
    for (const std::int32_t q : start.outside) {
      if (const double h = height(start, q); h > best) best = h, eye = q;
    }
    // The faces it sees, grown from this one across shared edges, and the horizon around them.
    visible.clear();
    horizon_from.clear();
    horizon_to.clear();
    seen.assign(faces.size(), 0);
    stack.assign(1, static_cast<std::int32_t>(next));
    seen[next] = 1;
    while (!stack.empty()) {
      const std::int32_t f = stack.back();
      stack.pop_back();
      visible.push_back(f);
      for (int k = 0; k < 3; ++k) {
        const std::int32_t u = faces[static_cast<std::size_t>(f)].v[k], v = faces[static_cast<std::size_t>(f)].v[(k + 1) % 3];
        const std::int32_t g = edge_face.at(key(v, u));
        if (seen[static_cast<std::size_t>(g)] == 1) continue;
        if (seen[static_cast<std::size_t>(g)] == 0 && above(faces[static_cast<std::size_t>(g)], eye)) {
          seen[static_cast<std::size_t>(g)] = 1;
          stack.push_back(g);
        } else {
          seen[static_cast<std::size_t>(g)] = 2;  // seen, and not visible
          horizon_from.push_back(u);
          horizon_to.push_back(v);
        }
      }
    }
    // Every edge between a visible face and one that is not is on the
    // horizon (recorded above from the visible side, in its direction).
    loose.clear();
    for (const std::int32_t f : visible) {
      HullFace& gone = faces[static_cast<std::size_t>(f)];
      for (const std::int32_t q : gone.outside)
        if (q != eye) loose.push_back(q);
      gone.outside.clear();
      gone.outside.shrink_to_fit();
      gone.alive = false;
      for (int k = 0; k < 3; ++k) {
        const auto it = edge_face.find(key(gone.v[k], gone.v[(k + 1) % 3]));
        if (it != edge_face.end() && it->second == f) edge_face.erase(it);
      }
    }
    created.clear();
    for (std::size_t k = 0; k < horizon_from.size(); ++k) created.push_back(add_face(horizon_from[k], horizon_to[k], eye));
    for (const std::int32_t q : loose) assign(q, created.data(), created.size());
  }
  for (const HullFace& f : faces) {
    if (f.alive) out.push_back({points[f.v[0]], points[f.v[1]], points[f.v[2]]});
  }
  return out;
}

}  // namespace coverpath::detail
