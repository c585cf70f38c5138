#include "capsule_mesh.h"

#include "segment_distance.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace coverpath::detail {
namespace {

constexpr std::int32_t kLeafSize = 4;

// Does segment a–b meet the box grown by `reach` on every side? The slab test
// on the grown box: a superset of the points within `reach`, so it only
// prunes what is certainly farther.
bool segment_meets_box(const Eigen::Vector3d& a, const Eigen::Vector3d& d, const Eigen::AlignedBox3d& box,
                       double reach) {
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 3; ++k) {
    const double lo = box.min()[k] - reach, hi = box.max()[k] + reach;
    if (std::abs(d[k]) < 1e-300) {
      if (a[k] < lo || a[k] > hi) return false;
      continue;
    }
    double s0 = (lo - a[k]) / d[k], s1 = (hi - a[k]) / d[k];
    if (s0 > s1) std::swap(s0, s1);
    t0 = std::max(t0, s0);
    t1 = std::min(t1, s1);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

double point_triangle_distance_squared(const Eigen::Vector3d& p, const Eigen::Vector3d& t0, const Eigen::Vector3d& t1,
                                       const Eigen::Vector3d& t2) {
  // The Voronoi regions of the triangle's corners, edges and face, in turn
  // (Ericson, Real-Time Collision Detection, 5.1.5).
  const Eigen::Vector3d ab = t1 - t0, ac = t2 - t0, ap = p - t0;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - t1;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    return (ap - v * ab).squaredNorm();
  }
  const Eigen::Vector3d cp = p - t2;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    return (ap - w * ac).squaredNorm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return (bp - w * (t2 - t1)).squaredNorm();
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {  // a degenerate triangle: it is its edges
    return std::min({segment_distance_squared(p, p, t0, t1), segment_distance_squared(p, p, t1, t2),
                     segment_distance_squared(p, p, t2, t0)});
  }
  const double v = vb / sum, w = vc / sum;
  return (ap - v * ab - w * ac).squaredNorm();
}

double segment_triangle_distance_squared(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& t0,
                                         const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
  // The segment crosses the face: 0. Otherwise the closest pair has an end of
  // the segment or a point of the triangle's boundary in it.
  const Eigen::Vector3d n = (t1 - t0).cross(t2 - t0);
  const double da = n.dot(a - t0), db = n.dot(b - t0);
  if (((da <= 0.0 && db >= 0.0) || (da >= 0.0 && db <= 0.0)) && da != db) {
    const Eigen::Vector3d x = a + (da / (da - db)) * (b - a);
    const double e0 = n.dot((t1 - t0).cross(x - t0)), e1 = n.dot((t2 - t1).cross(x - t1)),
                 e2 = n.dot((t0 - t2).cross(x - t2));
    if (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) return 0.0;
  }
  return std::min({point_triangle_distance_squared(a, t0, t1, t2), point_triangle_distance_squared(b, t0, t1, t2),
                   segment_distance_squared(a, b, t0, t1), segment_distance_squared(a, b, t1, t2),
                   segment_distance_squared(a, b, t2, t0)});
}

CapsuleMesh::CapsuleMesh(const TriMesh& mesh) {
  const std::int32_t n = mesh.num_faces();
  std::vector<std::int32_t> order(static_cast<std::size_t>(n));
  for (std::int32_t f = 0; f < n; ++f) order[static_cast<std::size_t>(f)] = f;
  nodes_.reserve(static_cast<std::size_t>(2 * n / kLeafSize + 2));
  corners_.reserve(static_cast<std::size_t>(3 * n));
  if (n > 0) build(mesh, order, 0, n);
}

std::int32_t CapsuleMesh::build(const TriMesh& mesh, std::vector<std::int32_t>& order, std::int32_t begin,
                                std::int32_t end) {
  const auto index = static_cast<std::int32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, centres;
  for (std::int32_t k = begin; k < end; ++k) {
    const std::int32_t f = order[static_cast<std::size_t>(k)];
    for (int c = 0; c < 3; ++c) box.extend(mesh.vertex(mesh.faces()(f, c)));
    centres.extend(mesh.centroid(f));
  }
  nodes_[static_cast<std::size_t>(index)].box = box;
  if (end - begin <= kLeafSize) {
    nodes_[static_cast<std::size_t>(index)].first = static_cast<std::int32_t>(corners_.size() / 3);
    nodes_[static_cast<std::size_t>(index)].count = end - begin;
    for (std::int32_t k = begin; k < end; ++k) {
      const std::int32_t f = order[static_cast<std::size_t>(k)];
      for (int c = 0; c < 3; ++c) corners_.push_back(mesh.vertex(mesh.faces()(f, c)));
    }
    return index;
  }
  // Split at the median centroid along the longest side (ties by face id, so
  // the tree is the same on every run).
  Eigen::Index axis = 0;
  centres.sizes().maxCoeff(&axis);
  const std::int32_t mid = begin + (end - begin) / 2;
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, [&](std::int32_t x, std::int32_t y) {
    const double cx = mesh.centroid(x)[axis], cy = mesh.centroid(y)[axis];
    return cx < cy || (cx == cy && x < y);
  });
  build(mesh, order, begin, mid);
  const std::int32_t right = build(mesh, order, mid, end);
  nodes_[static_cast<std::size_t>(index)].first = right;
  return index;
}

template <typename Leaf>
void CapsuleMesh::visit(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const double& reach, Leaf&& leaf) const {
  if (nodes_.empty()) return;
  const Eigen::Vector3d d = b - a;
  std::array<std::int32_t, 64> stack{};
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const std::int32_t i = stack[--top];
    const Node& node = nodes_[static_cast<std::size_t>(i)];
    if (!segment_meets_box(a, d, node.box, reach)) continue;
    if (node.count > 0) {
      for (std::int32_t t = node.first; t < node.first + node.count; ++t) {
        const auto k = static_cast<std::size_t>(3 * t);
        if (leaf(corners_[k], corners_[k + 1], corners_[k + 2])) return;
      }
      continue;
    }
    stack[top++] = node.first;  // right
    stack[top++] = i + 1;       // left, visited first
  }
}

bool cylinder_meets_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, const Eigen::Vector3d& t0,
                             const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
  const Eigen::Vector3d axis = b - a;
  const double length = axis.norm();
  if (length <= 1e-300) return point_triangle_distance_squared(a, t0, t1, t2) < radius * radius;
  const Eigen::Vector3d u = axis / length;
  // The triangle clipped to the slab 0 <= (p - a)·u <= length: a convex
  // polygon of at most five corners.
  std::array<Eigen::Vector3d, 8> poly{t0, t1, t2}, next{};
  std::size_t count = 3;
  for (const int side : {0, 1}) {
    auto inside = [&](const Eigen::Vector3d& p) {
      const double s = (p - a).dot(u);
      return side == 0 ? s >= 0.0 : s <= length;
    };
    auto level = [&](const Eigen::Vector3d& p) { return (p - a).dot(u) - (side == 0 ? 0.0 : length); };
    std::size_t kept = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector3d& p = poly[i];
      const Eigen::Vector3d& q = poly[(i + 1) % count];
      const bool in_p = inside(p), in_q = inside(q);
      if (in_p) next[kept++] = p;
      if (in_p != in_q) {
        const double lp = level(p), lq = level(q);
        next[kept++] = p + (q - p) * (lp / (lp - lq));
      }
    }
    count = kept;
    poly = next;
    if (count == 0) return false;
  }
  const double r2 = radius * radius;
  // The axis pierces the piece (inside the slab, so within the cylinder's length).
  const Eigen::Vector3d n = (t1 - t0).cross(t2 - t0);
  const double along = n.dot(u);
  if (std::abs(along) > 1e-14 * n.norm()) {
    const Eigen::Vector3d x = a + u * (n.dot(t0 - a) / along);
    const double s = (x - a).dot(u);
    if (s >= 0.0 && s <= length) {
      const Eigen::Vector3d c0 = (t0 - x).cross(t1 - x), c1 = (t1 - x).cross(t2 - x), c2 = (t2 - x).cross(t0 - x);
      if (c0.dot(n) >= 0.0 && c1.dot(n) >= 0.0 && c2.dot(n) >= 0.0) return true;
    }
  }
  // Otherwise the piece's nearest point to the axis lies on its boundary;
  // inside the slab the axis segment stands for the whole line.
  for (std::size_t i = 0; i < count; ++i) {
    if (segment_distance_squared(poly[i], poly[(i + 1) % count], a, b) < r2) return true;
  }
  return false;
}

bool CapsuleMesh::touches(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) const {
  const double r2 = radius * radius;
  bool hit = false;
  visit(a, b, radius, [&](const Eigen::Vector3d& t0, const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
    hit = segment_triangle_distance_squared(a, b, t0, t1, t2) < r2;
    return hit;
  });
  return hit;
}

bool CapsuleMesh::touches_cylinder(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) const {
  bool hit = false;
  visit(a, b, radius, [&](const Eigen::Vector3d& t0, const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
    hit = cylinder_meets_triangle(a, b, radius, t0, t1, t2);
    return hit;
  });
  return hit;
}

bool triangle_meets_box(const Eigen::Vector3d& t0, const Eigen::Vector3d& t1, const Eigen::Vector3d& t2,
                        const Eigen::Vector3d& half) {
  // Separated along `axis` when the triangle's projection misses the box's.
  auto separated = [&](const Eigen::Vector3d& axis) {
    const double p0 = axis.dot(t0), p1 = axis.dot(t1), p2 = axis.dot(t2);
    const double r = half.dot(axis.cwiseAbs());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  for (int k = 0; k < 3; ++k) {
    if (separated(Eigen::Vector3d::Unit(k))) return false;
  }
  const std::array<Eigen::Vector3d, 3> edges{t1 - t0, t2 - t1, t0 - t2};
  if (separated(edges[0].cross(edges[1]))) return false;
  for (const Eigen::Vector3d& e : edges)
    for (int k = 0; k < 3; ++k) {
      if (separated(Eigen::Vector3d::Unit(k).cross(e))) return false;
    }
  return true;
}

bool CapsuleMesh::touches_box(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half) const {
  // The tree's query is a segment grown by a reach: the box's centre grown
  // by its half-diagonal holds the whole box.
  const Eigen::Vector3d centre = pose.translation();
  const Eigen::Isometry3d to_box = pose.inverse();
  bool hit = false;
  visit(centre, centre, half.norm(), [&](const Eigen::Vector3d& t0, const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
    hit = triangle_meets_box(to_box * t0, to_box * t1, to_box * t2, half);
    return hit;
  });
  return hit;
}

double CapsuleMesh::distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double cap) const {
  double best = cap;
  double best2 = cap * cap;
  visit(a, b, best, [&](const Eigen::Vector3d& t0, const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
    const double d2 = segment_triangle_distance_squared(a, b, t0, t1, t2);
    if (d2 < best2) {
      best2 = d2;
      best = std::sqrt(d2);
    }
    return best2 == 0.0;
  });
  return best;
}

}  // namespace coverpath::detail
