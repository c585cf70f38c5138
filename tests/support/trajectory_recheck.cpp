// The independent re-check. Nothing here may call CollisionChecker,
// joint_frames / forward_kinematics, RayCaster or src/robot/trajectory.cpp:
// a mistake shared with them would go unseen. Embree is used through its C
// API directly, with our own distance callback.
#include "trajectory_recheck.h"

#include "coverpath/robot/serial_chain.h"

#include <embree3/rtcore.h>
#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>

namespace coverpath::test {
namespace {

using Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- distances ---------------------------------------------------------------

double point_segment_distance(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

bool degenerate(const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const double scale = std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (c - b).squaredNorm()});
  return (b - a).cross(c - a).squaredNorm() <= 1e-24 * scale * scale;
}

// Minimises a convex function of t ∈ [0, 1] by golden section and returns a
// lower bound on its minimum: f is `lipschitz`-Lipschitz, and the minimiser
// stays inside the final bracket.
template <class F>
double convex_minimum_lower_bound(const F& f, double lipschitz) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = 0.0, hi = 1.0;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  double best = std::min({f(0.0), f(1.0), f1, f2});
  if (best <= 0.0) return 0.0;
  for (int it = 0; it < 60; ++it) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = f(x1);
      best = std::min(best, f1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = f(x2);
      best = std::min(best, f2);
    }
    if (best <= 0.0) return 0.0;
  }
  return std::max(0.0, best - lipschitz * (hi - lo));
}

// Convex sets by their closest-point map and support function, for the
// flat-ended nozzle.
struct TriangleSet {
  Vector3d a, b, c;
  Vector3d inner() const { return (a + b + c) / 3.0; }
  Vector3d closest(const Vector3d& p) const { return closest_point_on_triangle(p, a, b, c); }
  Vector3d support(const Vector3d& v) const {
    const double da = v.dot(a), db = v.dot(b), dc = v.dot(c);
    return da >= db && da >= dc ? a : (db >= dc ? b : c);
  }
};

struct BoxSet {
  Eigen::Isometry3d pose;
  Vector3d half;
  Vector3d inner() const { return pose.translation(); }
  Vector3d closest(const Vector3d& p) const {
    const Vector3d local = pose.linear().transpose() * (p - pose.translation());
    return pose * local.cwiseMax(-half).cwiseMin(half);
  }
  Vector3d support(const Vector3d& v) const {
    const Vector3d local = pose.linear().transpose() * v;
    return pose * Vector3d(std::copysign(half.x(), local.x()), std::copysign(half.y(), local.y()),
                           std::copysign(half.z(), local.z()));
  }
};

struct CapsuleSet {
  Vector3d p0, p1;
  double r;
  Vector3d inner() const { return 0.5 * (p0 + p1); }
  Vector3d closest(const Vector3d& p) const {
    const Vector3d e = p1 - p0;
    const double l2 = e.squaredNorm();
    const Vector3d q = p0 + (l2 > 0.0 ? std::clamp((p - p0).dot(e) / l2, 0.0, 1.0) : 0.0) * e;
    const double d = (p - q).norm();
    return d <= r ? p : Vector3d(q + (p - q) * (r / d));
  }
  Vector3d support(const Vector3d& v) const { return (v.dot(p0) >= v.dot(p1) ? p0 : p1) + r * v.normalized(); }
};

struct CylinderSet {
  SolidCylinder c;
  Vector3d inner() const { return c.centre; }
  Vector3d closest(const Vector3d& p) const {
    const Vector3d d = p - c.centre;
    const double s = d.dot(c.axis);
    const Vector3d w = d - s * c.axis;
    const double rho = w.norm();
    return c.centre + std::clamp(s, -c.half_length, c.half_length) * c.axis +
           (rho > c.radius ? Vector3d(w * (c.radius / rho)) : w);
  }
  Vector3d support(const Vector3d& v) const {
    const double along = v.dot(c.axis);
    Vector3d across = v - along * c.axis;
    // Again: for v along the axis, rounding leaves an across part with an
    // axial component that normalising would blow up to the radius.
    across -= across.dot(c.axis) * c.axis;
    const double n = across.norm();
    return c.centre + std::copysign(c.half_length, along) * c.axis +
           (n > 0.0 ? Vector3d(across * (c.radius / n)) : Vector3d::Zero());
  }
};

// Alternating projections between two convex sets converge to a closest
// pair; the plane normal to each step's difference separates them by the
// support gap, a lower bound whatever the convergence. Returns the best such
// bound (≤ 0 when they meet, or before they are told apart).
template <class A, class B>
double separating_plane_bound(const A& a, const B& b, double known_lower) {
  Vector3d y = b.inner();
  double lower = known_lower;
  for (int it = 0; it < 100; ++it) {
    const Vector3d x = a.closest(y);
    y = b.closest(x);
    const Vector3d d = x - y;
    const double upper = d.norm();
    if (upper <= 1e-12) return std::min(lower, 0.0);  // a common point
    const Vector3d v = d / upper;                     // from B towards A
    lower = std::max(lower, v.dot(a.support(-v)) - v.dot(b.support(v)));
    if (upper - lower <= 1e-11) break;
  }
  return lower;
}

SolidCylinder cylinder_on(const Vector3d& from, const Vector3d& to, double radius) {
  const double length = (to - from).norm();
  return {0.5 * (from + to), length > 0.0 ? Vector3d((to - from) / length) : Vector3d::UnitZ(), 0.5 * length, radius};
}

// The cylinder against a triangle, stopping as soon as a bound reaches `enough`.
double cylinder_triangle_gap(const SolidCylinder& c, const Vector3d& a, const Vector3d& b, const Vector3d& t,
                             double enough) {
  const Vector3d e0 = c.centre - c.half_length * c.axis, e1 = c.centre + c.half_length * c.axis;
  // As a capsule (the cylinder lies within radius of its axis).
  double lower = segment_triangle_distance(e0, e1, a, b, t) - c.radius;
  if (lower >= enough) return lower;
  // Axial and radial gaps apart: |p − y|² ≥ (axial)² + (radial)² for every
  // p in the triangle and y in the cylinder, each part at least its minimum.
  const double s_a = (a - c.centre).dot(c.axis), s_b = (b - c.centre).dot(c.axis), s_t = (t - c.centre).dot(c.axis);
  const double s_lo = std::min({s_a, s_b, s_t}), s_hi = std::max({s_a, s_b, s_t});
  const double axial = std::max({0.0, s_lo - c.half_length, -c.half_length - s_hi});
  // The triangle's distance from the axis line (its span over the triangle suffices).
  const double radial =
      std::max(0.0, segment_triangle_distance(c.centre + s_lo * c.axis, c.centre + s_hi * c.axis, a, b, t) - c.radius);
  lower = std::max(lower, std::hypot(axial, radial));
  if (lower >= enough) return lower;
  return separating_plane_bound(CylinderSet{c}, TriangleSet{a, b, t}, lower);
}

// ---- Embree, wrapped once ------------------------------------------------------

void on_embree_error(void* user, RTCError code, const char* message) {
  auto* last = static_cast<std::string*>(user);
  if (last->empty())
    last->assign("Embree error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : ""));
}

// A triangle mesh in an Embree BVH, with its own double-precision copy for the
// exact distances (Embree's single-precision boxes only prune, padded).
class MeshScene {
 public:
  MeshScene(RTCDevice device, const std::string* error, std::string name, Vertices vertices, Faces faces)
      : name_(std::move(name)), vertices_(std::move(vertices)), faces_(std::move(faces)) {
    scene_ = rtcNewScene(device);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v =
        static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                    3 * sizeof(float), static_cast<std::size_t>(vertices_.rows())));
    auto* f =
        static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                       3 * sizeof(unsigned), static_cast<std::size_t>(faces_.rows())));
    if (v == nullptr || f == nullptr) throw std::runtime_error("recheck: Embree buffers for " + name_ + ": " + *error);
    for (Eigen::Index i = 0; i < vertices_.rows(); ++i)
      for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(vertices_(i, k));
    for (Eigen::Index i = 0; i < faces_.rows(); ++i)
      for (int k = 0; k < 3; ++k) f[3 * i + k] = static_cast<unsigned>(faces_(i, k));
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene_);
    if (!error->empty()) throw std::runtime_error("recheck: Embree scene for " + name_ + ": " + *error);
    box_.setEmpty();
    ball_centre_.resize(faces_.rows());
    ball_radius_.resize(faces_.rows());
    for (Eigen::Index i = 0; i < faces_.rows(); ++i) {
      const Vector3d a = vertex(faces_(i, 0)), b = vertex(faces_(i, 1)), c = vertex(faces_(i, 2));
      box_.extend(a).extend(b).extend(c);
      ball_centre_[i] = (a + b + c) / 3.0;
      ball_radius_[i] = std::sqrt(std::max({(a - ball_centre_[i]).squaredNorm(), (b - ball_centre_[i]).squaredNorm(),
                                            (c - ball_centre_[i]).squaredNorm()})) *
                        (1.0 + 1e-12);
    }
    box_pose_ = Eigen::Isometry3d::Identity();
    box_pose_.translation() = box_.center();
  }
  ~MeshScene() {
    if (scene_ != nullptr) rtcReleaseScene(scene_);
  }
  MeshScene(const MeshScene&) = delete;
  MeshScene& operator=(const MeshScene&) = delete;

  Vector3d vertex(std::int32_t i) const { return vertices_.row(i).transpose(); }

  // The distance from segment p0p1 to the surface when below `limit`, else
  // infinity (never a value near the limit, which rounding could make win).
  // With `cylinder`, the distance of that flat-ended cylinder on the segment,
  // plus its radius (so both compare as distances from the axis).
  double segment_distance(const Vector3d& p0, const Vector3d& p1, double limit,
                          const SolidCylinder* cylinder = nullptr) const {
    if (!(limit > 0.0)) return kInf;
    // The mesh's box first: a lower bound, and cheap.
    if (segment_box_distance(p0, p1, box_pose_, box_.sizes()) >= limit) return kInf;
    // A point query searches a ball, so the segment goes in short pieces:
    // every triangle within `best` of a piece lies within best + half a piece
    // of its midpoint, and a long link's ball would hold most of the part.
    const int pieces = std::max(1, static_cast<int>(std::ceil((p1 - p0).norm() / kPieceM)));
    Search s{this, cylinder, p0, p1, 0.0, limit};
    for (int i = 0; i < pieces; ++i) {
      s.q0 = p0 + (p1 - p0) * (double(i) / pieces);
      s.q1 = p0 + (p1 - p0) * (double(i + 1) / pieces);
      s.half_length = 0.5 * (s.q1 - s.q0).norm();
      if (segment_box_distance(s.q0, s.q1, box_pose_, box_.sizes()) >= s.best) continue;
      RTCPointQuery query;
      const Vector3d mid = 0.5 * (s.q0 + s.q1);
      query.x = static_cast<float>(mid.x());
      query.y = static_cast<float>(mid.y());
      query.z = static_cast<float>(mid.z());
      query.time = 0.0f;
      query.radius = s.radius();
      RTCPointQueryContext context;
      rtcInitPointQueryContext(&context);
      rtcPointQuery(scene_, &query, &context, &MeshScene::visit, &s);
    }
    return s.best < limit ? s.best : kInf;
  }

  // Ray crossings from p along d (parity decides inside).
  int crossings(const Vector3d& p, const Vector3d& d) const {
    int count = 0;
    float t_near = 0.0f;
    for (int guard = 0; guard < 1000000; ++guard) {
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      RTCRayHit rh{};
      rh.ray.org_x = static_cast<float>(p.x());
      rh.ray.org_y = static_cast<float>(p.y());
      rh.ray.org_z = static_cast<float>(p.z());
      rh.ray.dir_x = static_cast<float>(d.x());
      rh.ray.dir_y = static_cast<float>(d.y());
      rh.ray.dir_z = static_cast<float>(d.z());
      rh.ray.tnear = t_near;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = 0xFFFFFFFFu;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene_, &context, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return count;
      ++count;
      // Past this hit, by a margin single precision can resolve.
      t_near = std::max(rh.ray.tfar * (1.0f + 1e-6f), rh.ray.tfar + 1e-9f);
    }
    throw std::runtime_error("recheck: ray crossing count did not end for " + name_);
  }

 private:
  static constexpr double kPieceM = 0.025;

  struct Search {
    const MeshScene* mesh;
    const SolidCylinder* cylinder;
    Vector3d q0, q1;  // the piece being searched
    double half_length;
    double best;
    // Padded for the float boxes and query point.
    float radius() const {
      const double r = best + half_length;
      return static_cast<float>(r * (1.0 + 1e-6) + 1e-6);
    }
  };

  static bool visit(RTCPointQueryFunctionArguments* args) {
    auto* s = static_cast<Search*>(args->userPtr);
    const MeshScene& m = *s->mesh;
    const unsigned face = args->primID;
    // The triangle's bounding ball first: most candidates end here.
    if (point_segment_distance(m.ball_centre_[face], s->q0, s->q1) - m.ball_radius_[face] >= s->best) return false;
    const auto f = m.faces_.row(face);
    const Vector3d a = m.vertex(f[0]), b = m.vertex(f[1]), c = m.vertex(f[2]);
    const SolidCylinder* cyl = s->cylinder;
    if (cyl != nullptr) {
      // Beyond a flat end the axial gap alone counts, and the triangle's ball
      // bounds its radial gap: cheap, and it settles most triangles facing the tip.
      const double s_a = (a - cyl->centre).dot(cyl->axis), s_b = (b - cyl->centre).dot(cyl->axis);
      const double s_c = (c - cyl->centre).dot(cyl->axis);
      const double axial =
          std::max({0.0, std::min({s_a, s_b, s_c}) - cyl->half_length, -cyl->half_length - std::max({s_a, s_b, s_c})});
      const Vector3d w = m.ball_centre_[face] - cyl->centre;
      const double radial =
          std::max(0.0, (w - w.dot(cyl->axis) * cyl->axis).norm() - m.ball_radius_[face] - cyl->radius);
      if (std::hypot(axial, radial) + cyl->radius >= s->best) return false;
    }
    double d = segment_triangle_distance(s->q0, s->q1, a, b, c);
    if (d >= s->best) return false;
    if (cyl != nullptr) {
      // No closer than its axis, less the radius, and often farther at the flat ends.
      d = std::max(d, cylinder_triangle_gap(*cyl, a, b, c, s->best - cyl->radius) + cyl->radius);
      if (d >= s->best) return false;
    }
    s->best = d;
    args->query->radius = std::min(args->query->radius, s->radius());
    return true;
  }

  std::string name_;
  Vertices vertices_;
  Faces faces_;
  Eigen::AlignedBox3d box_;
  Eigen::Isometry3d box_pose_;
  std::vector<Vector3d> ball_centre_;  // per face: a ball holding the triangle
  std::vector<double> ball_radius_;
  RTCScene scene_ = nullptr;
};

// The part with every boundary loop closed by a fan from its centroid: the
// re-check treats an open scan as the solid it came from, so a body cannot
// slip in through a hole unseen, and parity has an inside.
TriMesh capped(const TriMesh& part, std::int32_t& holes) {
  std::map<std::pair<std::int32_t, std::int32_t>, std::pair<int, std::pair<std::int32_t, std::int32_t>>> edges;
  for (std::int32_t f = 0; f < part.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t u = part.faces()(f, k), v = part.faces()(f, (k + 1) % 3);
      auto& e = edges[std::minmax(u, v)];
      ++e.first;
      e.second = {u, v};
    }
  std::vector<std::pair<std::int32_t, std::int32_t>> boundary;
  for (const auto& [key, e] : edges)
    if (e.first == 1) boundary.push_back(e.second);
  holes = 0;
  if (boundary.empty()) return part;
  // Loops = components of the boundary edges (union-find on their vertices).
  std::vector<std::int32_t> parent(part.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& [u, v] : boundary) parent[find(u)] = find(v);
  std::map<std::int32_t, std::pair<Vector3d, int>> loops;  // root → (sum of corners, count)
  std::map<std::int32_t, bool> seen;
  for (const auto& [u, v] : boundary) {
    auto& l = loops.try_emplace(find(u), Vector3d::Zero(), 0).first->second;
    if (!seen[u]) {
      seen[u] = true;
      l.first += part.vertex(u);
      ++l.second;
    }
  }
  holes = static_cast<std::int32_t>(loops.size());
  Vertices v(part.num_vertices() + holes, 3);
  v.topRows(part.num_vertices()) = part.vertices();
  std::map<std::int32_t, std::int32_t> centre;
  std::int32_t next = part.num_vertices();
  for (const auto& [root, l] : loops) {
    v.row(next) = (l.first / l.second).transpose();
    centre[root] = next++;
  }
  Faces f(part.num_faces() + static_cast<Eigen::Index>(boundary.size()), 3);
  f.topRows(part.num_faces()) = part.faces();
  Eigen::Index row = part.num_faces();
  for (const auto& [u, w] : boundary) f.row(row++) << w, u, centre[find(u)];  // against the face's winding
  return TriMesh(v, f);
}

Eigen::Matrix3d rpy_rotation(const Vector3d& rpy) {
  // Roll, pitch, yaw about the fixed x, y, z axes: R = Rz(yaw) Ry(pitch) Rx(roll).
  const double cr = std::cos(rpy.x()), sr = std::sin(rpy.x()), cp = std::cos(rpy.y()), sp = std::sin(rpy.y());
  const double cy = std::cos(rpy.z()), sy = std::sin(rpy.z());
  Eigen::Matrix3d rx, ry, rz;
  rx << 1, 0, 0, 0, cr, -sr, 0, sr, cr;
  ry << cp, 0, sp, 0, 1, 0, -sp, 0, cp;
  rz << cy, -sy, 0, sy, cy, 0, 0, 0, 1;
  return rz * ry * rx;
}

// Position inside interval i at τ from its start, and the path length per joint.
Joints interval_position(const Joints& q, const Joints& v, const Joints& a, double tau) {
  return q + v * tau + 0.5 * a * tau * tau;
}
Joints interval_travel(const Joints& v, const Joints& a, double tau) {
  Joints out(v.size());
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    auto at = [&](double t) { return v[j] * t + 0.5 * a[j] * t * t; };
    const double turn = a[j] != 0.0 ? -v[j] / a[j] : -1.0;
    out[j] = turn > 0.0 && turn < tau ? std::abs(at(turn)) + std::abs(at(tau) - at(turn)) : std::abs(at(tau));
  }
  return out;
}

struct Obstacle3 {
  Obstacle source;
  std::unique_ptr<MeshScene> mesh;  // kMesh only, in the base frame
};

}  // namespace

// ---- public distances ------------------------------------------------------------

Vector3d closest_point_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  if (degenerate(a, b, c)) {
    // A sliver: its closest point lies on one of its edges.
    Vector3d best = a;
    for (const auto& [u, w] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const Vector3d e = w - u;
      const double l2 = e.squaredNorm();
      const Vector3d x = u + (l2 > 0.0 ? std::clamp((p - u).dot(e) / l2, 0.0, 1.0) : 0.0) * e;
      if ((p - x).squaredNorm() < (p - best).squaredNorm()) best = x;
    }
    return best;
  }
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double segment_segment_distance(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0, const Vector3d& q1) {
  // Ericson §5.1.9, then the endpoint distances as a floor for near-parallel
  // pairs, where the closed form loses digits.
  const Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 1e-30 && e <= 1e-30) return r.norm();
  if (a <= 1e-30) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-30) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  const double closed = (p0 + s * d1 - (q0 + t * d2)).norm();
  return std::min({closed, point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1),
                   point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)});
}

double segment_triangle_distance(const Vector3d& p0, const Vector3d& p1, const Vector3d& a, const Vector3d& b,
                                 const Vector3d& c) {
  if (!degenerate(a, b, c)) {
    // The segment pierces the triangle: distance 0.
    const Vector3d n = (b - a).cross(c - a);
    const double s0 = n.dot(p0 - a), s1 = n.dot(p1 - a);
    if ((s0 <= 0.0 && s1 >= 0.0) || (s0 >= 0.0 && s1 <= 0.0)) {
      if (s0 != s1) {
        const Vector3d x = p0 + (s0 / (s0 - s1)) * (p1 - p0);
        if (n.dot((b - a).cross(x - a)) >= 0.0 && n.dot((c - b).cross(x - b)) >= 0.0 &&
            n.dot((a - c).cross(x - c)) >= 0.0) {
          return 0.0;
        }
      }
    }
  }
  // Otherwise a closest pair has an endpoint of the segment or a point of the
  // triangle's boundary (two convex sets; interior-interior only when parallel,
  // where a boundary pair ties).
  return std::min({(p0 - closest_point_on_triangle(p0, a, b, c)).norm(),
                   (p1 - closest_point_on_triangle(p1, a, b, c)).norm(), segment_segment_distance(p0, p1, a, b),
                   segment_segment_distance(p0, p1, b, c), segment_segment_distance(p0, p1, c, a)});
}

double segment_box_distance(const Vector3d& p0, const Vector3d& p1, const Eigen::Isometry3d& pose,
                            const Vector3d& size) {
  const Eigen::Isometry3d inverse = pose.inverse();
  const Vector3d a = inverse * p0, b = inverse * p1, half = 0.5 * size;
  // The distance to a convex set is convex along a line.
  auto f = [&](double t) {
    const Vector3d x = a + t * (b - a);
    return (x.cwiseAbs() - half).cwiseMax(0.0).norm();
  };
  return convex_minimum_lower_bound(f, (b - a).norm());
}

double segment_cylinder_distance(const Vector3d& p0, const Vector3d& p1, const Eigen::Isometry3d& pose, double radius,
                                 double length) {
  const Eigen::Isometry3d inverse = pose.inverse();
  const Vector3d a = inverse * p0, b = inverse * p1;
  auto f = [&](double t) {
    const Vector3d x = a + t * (b - a);
    return std::hypot(std::max(0.0, std::hypot(x.x(), x.y()) - radius), std::max(0.0, std::abs(x.z()) - 0.5 * length));
  };
  return convex_minimum_lower_bound(f, (b - a).norm());
}

double cylinder_triangle_distance(const SolidCylinder& cylinder, const Vector3d& a, const Vector3d& b,
                                  const Vector3d& c) {
  return cylinder_triangle_gap(cylinder, a, b, c, kInf);
}

double cylinder_box_distance(const SolidCylinder& cylinder, const Eigen::Isometry3d& pose, const Vector3d& size) {
  const Vector3d e0 = cylinder.centre - cylinder.half_length * cylinder.axis;
  const Vector3d e1 = cylinder.centre + cylinder.half_length * cylinder.axis;
  const double lower = segment_box_distance(e0, e1, pose, size) - cylinder.radius;
  return separating_plane_bound(CylinderSet{cylinder}, BoxSet{pose, 0.5 * size}, lower);
}

double cylinder_capsule_distance(const SolidCylinder& cylinder, const Vector3d& p0, const Vector3d& p1, double radius) {
  const Vector3d e0 = cylinder.centre - cylinder.half_length * cylinder.axis;
  const Vector3d e1 = cylinder.centre + cylinder.half_length * cylinder.axis;
  const double lower = segment_segment_distance(e0, e1, p0, p1) - cylinder.radius - radius;
  return separating_plane_bound(CylinderSet{cylinder}, CapsuleSet{p0, p1, radius}, lower);
}

double cylinder_cylinder_distance(const SolidCylinder& a, const SolidCylinder& b) {
  const Vector3d e0 = a.centre - a.half_length * a.axis, e1 = a.centre + a.half_length * a.axis;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), b.axis).toRotationMatrix();
  pose.translation() = b.centre;
  const double lower = segment_cylinder_distance(e0, e1, pose, b.radius, 2.0 * b.half_length) - a.radius;
  return separating_plane_bound(CylinderSet{a}, CylinderSet{b}, lower);
}

// ---- files -------------------------------------------------------------------------

TrajectoryFile read_trajectory_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  const nlohmann::json j = nlohmann::json::parse(in);
  auto need = [&](const nlohmann::json& node, const char* key) -> const nlohmann::json& {
    if (!node.contains(key)) throw std::runtime_error(path.string() + ": no '" + key + "'");
    return node.at(key);
  };
  auto joints = [&](const nlohmann::json& node, const char* key) {
    const nlohmann::json& list = need(node, key);
    if (!list.is_array() || list.empty() || list.size() > static_cast<std::size_t>(kMaxJoints))
      throw std::runtime_error(path.string() + ": '" + key + "' needs one number per joint");
    Joints q(static_cast<Eigen::Index>(list.size()));
    for (std::size_t k = 0; k < list.size(); ++k) q[static_cast<Eigen::Index>(k)] = list[k].get<double>();
    return q;
  };
  TrajectoryFile t;
  t.robot = need(j, "robot").get<std::string>();
  t.duration_s = need(j, "duration_s").get<double>();
  for (const auto& p : need(j, "points")) {
    t.times.push_back(need(p, "time_from_start").get<double>());
    t.positions.push_back(joints(p, "positions"));
    t.velocities.push_back(joints(p, "velocities"));
    t.accelerations.push_back(joints(p, "accelerations"));
  }
  for (const auto& d : need(j, "dwells")) {
    t.dwells.push_back({need(d, "cluster").get<std::int32_t>(), need(d, "start_s").get<double>(),
                        need(d, "duration_s").get<double>()});
  }
  return t;
}

std::vector<ToolpathPose> read_toolpath_yaml(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::vector<ToolpathPose> out;
  std::string line;
  while (std::getline(in, line)) {
    ToolpathPose p;
    double x, y, z, qw, qx, qy, qz;
    if (std::sscanf(line.c_str(), " - {cluster: %d, pose: [%lf, %lf, %lf, %lf, %lf, %lf, %lf]}", &p.cluster, &x, &y, &z,
                    &qw, &qx, &qy, &qz) != 8) {
      continue;
    }
    p.tcp.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    p.tcp.translation() = Vector3d(x, y, z);
    out.push_back(p);
  }
  return out;
}

// ---- the motion ------------------------------------------------------------------

PiecewiseMotion::PiecewiseMotion(const TrajectoryFile& file)
    : times_(file.times), q_(file.positions), v_(file.velocities) {
  const std::size_t n = times_.size();
  if (n < 2 || q_.size() != n || v_.size() != n || file.accelerations.size() != n) {
    throw std::runtime_error("recheck: a trajectory needs two or more points with positions and velocities");
  }
  a_.resize(n - 1);
  travel_.assign(n, Joints::Zero(q_.front().size()));
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double dt = times_[i + 1] - times_[i];
    if (!(dt > 0.0))
      throw std::runtime_error("recheck: point times must increase (point " + std::to_string(i + 1) + ")");
    a_[i] = (v_[i + 1] - v_[i]) / dt;
    const Joints end = interval_position(q_[i], v_[i], a_[i], dt);
    worst_position_gap_rad_ = std::max(worst_position_gap_rad_, (q_[i + 1] - end).cwiseAbs().maxCoeff());
    // The path includes the (tiny) step from the model's end to the next point.
    travel_[i + 1] = travel_[i] + interval_travel(v_[i], a_[i], dt) + (q_[i + 1] - end).cwiseAbs();
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Joints left = a_[i == 0 ? 0 : i - 1], right = a_[std::min(i, n - 2)];
    const Joints lo = left.cwiseMin(right), hi = left.cwiseMax(right);
    const Joints& published = file.accelerations[i];
    worst_acceleration_gap_ =
        std::max(worst_acceleration_gap_, std::max((lo - published).maxCoeff(), (published - hi).maxCoeff()));
  }
}

std::size_t PiecewiseMotion::interval(double t) const {
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const std::size_t i = it == times_.begin() ? 0 : static_cast<std::size_t>(it - times_.begin()) - 1;
  return std::min(i, times_.size() - 2);
}

Joints PiecewiseMotion::position(double t) const {
  if (t >= times_.back()) return q_.back();
  const std::size_t i = interval(t);
  return interval_position(q_[i], v_[i], a_[i], std::max(0.0, t - times_[i]));
}

Joints PiecewiseMotion::travel(double t) const {
  if (t >= times_.back()) return travel_.back();
  const std::size_t i = interval(t);
  return travel_[i] + interval_travel(v_[i], a_[i], std::max(0.0, t - times_[i]));
}

double PiecewiseMotion::worst_acceleration_ratio(const Joints& max_acceleration) const {
  double worst = 0.0;
  for (const Joints& a : a_) worst = std::max(worst, (a.cwiseAbs().array() / max_acceleration.array()).maxCoeff());
  return worst;
}

double PiecewiseMotion::worst_velocity_ratio(const Joints& max_velocity) const {
  // Velocity is linear inside an interval: its extremes are at the points.
  double worst = 0.0;
  for (const Joints& v : v_) worst = std::max(worst, (v.cwiseAbs().array() / max_velocity.array()).maxCoeff());
  return worst;
}

double PiecewiseMotion::worst_limit_excess_rad(const Joints& lower, const Joints& upper) const {
  double worst = -kInf;
  auto check = [&](const Joints& q) { worst = std::max({worst, (q - upper).maxCoeff(), (lower - q).maxCoeff()}); };
  for (std::size_t i = 0; i + 1 < times_.size(); ++i) {
    check(q_[i]);
    const double dt = times_[i + 1] - times_[i];
    for (Eigen::Index j = 0; j < q_[i].size(); ++j) {
      // A joint that turns inside the interval peaks there.
      if (a_[i][j] == 0.0) continue;
      const double turn = -v_[i][j] / a_[i][j];
      if (turn > 0.0 && turn < dt) check(interval_position(q_[i], v_[i], a_[i], turn));
    }
  }
  check(q_.back());
  return worst;
}

// ---- the model -------------------------------------------------------------------------

struct TrajectoryRecheck::Impl {
  // Frame k+1 = frame k · origin_k · R(axis_k, q_k) · post_k: a UR's DH rows
  // (origin the identity, axis z, post Tz(d) Tx(a) Rx(alpha), typed here), or
  // a URDF arm's joints as the cell holds them (post the identity but for
  // the last joint's, the tip).
  struct Joint {
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity(), post = Eigen::Isometry3d::Identity();
    Vector3d axis = Vector3d::UnitZ();
  };
  std::vector<Joint> joints;
  bool by_link = false;  // a URDF arm: neighbours by link, not by body
  std::set<std::pair<std::string, std::string>> allowed;  // body pairs never checked
  double tool_length = 0.0;
  std::vector<RecheckBody> bodies;  // links in chain order, then the nozzle
  std::vector<Obstacle3> obstacles;
  Eigen::Isometry3d part_pose = Eigen::Isometry3d::Identity();
  std::int32_t holes = 0;
  Joints reach;
  std::string embree_error;
  RTCDevice device = nullptr;
  std::unique_ptr<MeshScene> part;

  ~Impl() {
    part.reset();
    obstacles.clear();
    if (device != nullptr) rtcReleaseDevice(device);
  }

  ArmFrames frames(const Joints& q) const {
    ArmFrames t;
    t[0] = Eigen::Isometry3d::Identity();
    for (std::size_t i = 0; i < joints.size(); ++i) {
      const Joint& j = joints[i];
      Eigen::Matrix4d turn = Eigen::Matrix4d::Identity();
      turn.topLeftCorner<3, 3>() = Eigen::AngleAxisd(q[static_cast<Eigen::Index>(i)], j.axis).toRotationMatrix();
      t[i + 1] = Eigen::Isometry3d(t[i].matrix() * j.origin.matrix() * turn * j.post.matrix());
    }
    return t;
  }

  // Bodies the self test leaves out: a UR's within two places of each other
  // in the body list, a URDF arm's on the same or neighbouring links, and the
  // cell's allowed contacts (docs/robot.md).
  bool neighbours(std::size_t i, std::size_t k) const {
    if (allowed.contains({bodies[i].name, bodies[k].name}) || allowed.contains({bodies[k].name, bodies[i].name})) {
      return true;
    }
    return by_link ? std::abs(bodies[i].link - bodies[k].link) <= 1 : k < i + 3;
  }

  Clearance clearance(const Joints& q) const {
    const auto t = frames(q);
    std::vector<Vector3d> from(bodies.size()), to(bodies.size());
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      from[i] = t[bodies[i].frame] * bodies[i].a;
      to[i] = t[bodies[i].frame] * bodies[i].b;
    }
    Clearance c;
    c.environment_m = c.self_m = kInf;
    std::string env_body, env_other, self_body, self_other;
    auto cylinder = [&](std::size_t i) { return cylinder_on(from[i], to[i], bodies[i].radius); };
    // Self: bodies at least three links apart along the chain (docs/robot.md).
    for (std::size_t i = 0; i < bodies.size(); ++i)
      for (std::size_t k = i + 1; k < bodies.size(); ++k) {
        if (neighbours(i, k)) continue;
        double gap = 0.0;
        if (bodies[k].flat_ends) {
          gap = cylinder_capsule_distance(cylinder(k), from[i], to[i], bodies[i].radius);
        } else if (bodies[i].flat_ends) {
          gap = cylinder_capsule_distance(cylinder(i), from[k], to[k], bodies[k].radius);
        } else {
          gap = segment_segment_distance(from[i], to[i], from[k], to[k]) - bodies[i].radius - bodies[k].radius;
        }
        if (gap < c.self_m) {
          c.self_m = gap;
          self_body = bodies[i].name;
          self_other = bodies[k].name;
        }
      }
    // Obstacles, analytically; the base stands on the table and is not tested against it.
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      const RecheckBody& body = bodies[i];
      const SolidCylinder nozzle = cylinder(i);
      for (const Obstacle3& o : obstacles) {
        if (body.frame == 0 && o.source.name == "table") continue;
        const Obstacle& x = o.source;
        double gap = 0.0;
        switch (x.shape) {
          case Obstacle::Shape::kBox:
            gap = body.flat_ends ? cylinder_box_distance(nozzle, x.pose, x.size)
                                 : segment_box_distance(from[i], to[i], x.pose, x.size) - body.radius;
            break;
          case Obstacle::Shape::kCylinder:
            gap = body.flat_ends ? cylinder_cylinder_distance(
                                       nozzle, {x.pose.translation(), x.pose.linear().col(2), 0.5 * x.length, x.radius})
                                 : segment_cylinder_distance(from[i], to[i], x.pose, x.radius, x.length) - body.radius;
            break;
          case Obstacle::Shape::kMesh:
            gap = o.mesh->segment_distance(from[i], to[i], c.environment_m + body.radius,
                                           body.flat_ends ? &nozzle : nullptr) -
                  body.radius;
            break;
        }
        if (gap < c.environment_m) {
          c.environment_m = gap;
          env_body = body.name;
          env_other = x.name;
        }
      }
    }
    // The part last, bounded by what the obstacles already gave, nearest bodies first.
    for (std::size_t r = bodies.size(); r-- > 0;) {
      const double limit = std::isfinite(c.environment_m) ? c.environment_m + bodies[r].radius : 10.0;
      const SolidCylinder nozzle = cylinder(r);
      const double gap =
          part->segment_distance(from[r], to[r], limit, bodies[r].flat_ends ? &nozzle : nullptr) - bodies[r].radius;
      if (gap < c.environment_m) {
        c.environment_m = gap;
        env_body = bodies[r].name;
        env_other = "part";
      }
    }
    if (c.self_m < c.environment_m) {
      c.body = self_body;
      c.other = self_other;
    } else {
      c.body = env_body;
      c.other = env_other;
    }
    return c;
  }
};

TrajectoryRecheck::TrajectoryRecheck(const Cell& cell, const TriMesh& part) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  const ArmModel& m = cell.robot;
  const int n = m.dof();
  s.tool_length = cell.tool.length_m;
  s.by_link = m.chain != nullptr;
  for (const auto& [x, y] : cell.allowed_contacts) s.allowed.insert({x, y});
  for (const LinkCapsule& c : cell.links) s.bodies.push_back({c.name, c.frame, c.link, c.a, c.b, c.radius, false});
  s.bodies.push_back({"nozzle", n, n, Vector3d::Zero(), Vector3d(0, 0, cell.tool.length_m), cell.tool.radius_m, true});
  s.reach = Joints::Zero(n);
  if (m.chain == nullptr) {
    const std::array<double, 6> d = {m.d1, 0.0, 0.0, m.d4, m.d5, m.d6}, a = {0.0, m.a2, m.a3, 0.0, 0.0, 0.0};
    const std::array<double, 6> alpha = {M_PI / 2, 0.0, 0.0, M_PI / 2, -M_PI / 2, 0.0};
    for (std::size_t j = 0; j < 6; ++j) {
      Impl::Joint joint;
      joint.post = Eigen::Translation3d(a[j], 0.0, d[j]) * Eigen::AngleAxisd(alpha[j], Vector3d::UnitX());
      s.joints.push_back(joint);
    }
    // Joint j (0-based) turns frames j+1..6 about frame j's z axis. Frame j+1
    // sits at radius |a_j| from that axis whatever q_j (d_j runs along it); a
    // body fixed in frame j+1 keeps its own radius about it; a body farther down
    // the chain is no farther from frame j+1's origin than the DH offsets on
    // the way plus its reach in its own frame.
    for (int j = 0; j < 6; ++j) {
      const double ca = std::cos(alpha[j]), sa = std::sin(alpha[j]);
      for (const RecheckBody& b : s.bodies) {
        if (b.frame < j + 1) continue;
        double r = 0.0;
        if (b.frame == j + 1) {
          // The radius about frame j's z of a point p of frame j+1: |(Tx(a) Rx(alpha) p)_xy|,
          // largest at an end of the segment (a convex function).
          for (const Vector3d& p : {b.a, b.b}) r = std::max(r, std::hypot(a[j] + p.x(), ca * p.y() - sa * p.z()));
        } else {
          r = std::abs(a[j]) + std::max(b.a.norm(), b.b.norm());
          for (int k = j + 1; k < b.frame; ++k) r += std::hypot(a[k], d[k]);
        }
        s.reach[j] = std::max(s.reach[j], r + b.radius);
      }
    }
  } else {
    for (int j = 0; j < n; ++j) {
      const ChainJoint& c = m.chain->joints[static_cast<std::size_t>(j)];
      Impl::Joint joint;
      joint.origin = c.origin;
      joint.axis = c.axis.normalized();
      if (j + 1 == n) joint.post = m.chain->tip;
      s.joints.push_back(joint);
    }
    // Joint j turns frames j+1..n about its axis, through the origin of its
    // own frame (frame j · origin_j). A point's distance from that axis is at
    // most its distance from that origin: a point of frame j+1 is |post_j p|
    // from it; a point farther down is no farther than the offsets on the way
    // (post_j, then origin and post of each joint between) plus its own reach.
    for (int j = 0; j < n; ++j) {
      const Impl::Joint& joint = s.joints[static_cast<std::size_t>(j)];
      for (const RecheckBody& b : s.bodies) {
        if (b.frame < j + 1) continue;
        double r = 0.0;
        if (b.frame == j + 1) {
          for (const Vector3d& p : {b.a, b.b}) r = std::max(r, (joint.post * p).norm());
        } else {
          r = joint.post.translation().norm() + std::max(b.a.norm(), b.b.norm());
          for (int k = j + 1; k < b.frame; ++k) {
            const Impl::Joint& between = s.joints[static_cast<std::size_t>(k)];
            r += between.origin.translation().norm() + between.post.translation().norm();
          }
        }
        s.reach[j] = std::max(s.reach[j], r + b.radius);
      }
    }
  }

  // The part: the documented placement, computed from the rotated vertices.
  const Eigen::Matrix3d rot = rpy_rotation(cell.part_rpy_rad);
  Eigen::AlignedBox3d box;
  box.setEmpty();
  for (std::int32_t f = 0; f < part.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) box.extend(Vector3d(rot * part.vertex(part.faces()(f, k))));
  const Vector3d bottom_centre(0.5 * (box.min().x() + box.max().x()), 0.5 * (box.min().y() + box.max().y()),
                               box.min().z());
  s.part_pose.linear() = rot;
  s.part_pose.translation() = cell.part_position_m - bottom_centre;
  const TriMesh closed = capped(part, s.holes);
  Vertices in_base = (closed.vertices() * rot.transpose()).rowwise() + s.part_pose.translation().transpose();

  s.device = rtcNewDevice(nullptr);
  if (s.device == nullptr) throw std::runtime_error("recheck: Embree could not create a device");
  rtcSetDeviceErrorFunction(s.device, on_embree_error, &s.embree_error);
  s.part = std::make_unique<MeshScene>(s.device, &s.embree_error, "part", std::move(in_base), closed.faces());

  for (const Obstacle& o : cell.obstacles) {
    Obstacle3 x{o, nullptr};
    if (o.shape == Obstacle::Shape::kMesh) {
      Vertices v = (o.mesh.vertices() * o.pose.linear().transpose()).rowwise() + o.pose.translation().transpose();
      x.mesh = std::make_unique<MeshScene>(s.device, &s.embree_error, o.name, std::move(v), o.mesh.faces());
    }
    s.obstacles.push_back(std::move(x));
  }
  // The holder: a box under the part's centre, from the table top (z = 0) to
  // the part's bottom.
  if (cell.holder && cell.part_position_m.z() > 0.0) {
    Obstacle h;
    h.name = "holder";
    h.shape = Obstacle::Shape::kBox;
    h.size = Vector3d(cell.holder_size_m.x(), cell.holder_size_m.y(), cell.part_position_m.z());
    h.pose = Eigen::Isometry3d::Identity();
    h.pose.translation() = Vector3d(cell.part_position_m.x(), cell.part_position_m.y(), 0.5 * cell.part_position_m.z());
    s.obstacles.push_back({h, nullptr});
  }
}

TrajectoryRecheck::~TrajectoryRecheck() = default;

const Eigen::Isometry3d& TrajectoryRecheck::part_pose() const { return impl_->part_pose; }
std::int32_t TrajectoryRecheck::capped_holes() const { return impl_->holes; }
const Joints& TrajectoryRecheck::reach_bound_m() const { return impl_->reach; }
const std::vector<RecheckBody>& TrajectoryRecheck::bodies() const { return impl_->bodies; }

ArmFrames TrajectoryRecheck::frames(const Joints& q) const { return impl_->frames(q); }

Eigen::Isometry3d TrajectoryRecheck::tcp(const Joints& q) const {
  Eigen::Isometry3d t = impl_->frames(q)[impl_->joints.size()];
  t.translation() += t.linear().col(2) * impl_->tool_length;
  return t;
}

Clearance TrajectoryRecheck::clearance(const Joints& q) const { return impl_->clearance(q); }

bool TrajectoryRecheck::outside_part(const Joints& q) const {
  const auto t = impl_->frames(q);
  const Vector3d directions[3] = {Vector3d(0.5773, 0.5774, 0.5776).normalized(),
                                  Vector3d(-0.31, 0.83, -0.46).normalized(), Vector3d(0.72, -0.12, -0.68).normalized()};
  for (const RecheckBody& b : impl_->bodies) {
    const Vector3d p = t[b.frame] * (0.5 * (b.a + b.b));
    const int parity = impl_->part->crossings(p, directions[0]) % 2;
    for (int k = 1; k < 3; ++k) {
      if (impl_->part->crossings(p, directions[k]) % 2 != parity) {
        throw std::runtime_error("recheck: ray parity disagrees for " + b.name + "; the capped part is not closed");
      }
    }
    if (parity == 1) return false;
  }
  return true;
}

RecheckResult TrajectoryRecheck::run(const PiecewiseMotion& motion, const RecheckOptions& options) const {
  const auto started = std::chrono::steady_clock::now();
  const double t0 = motion.start_s(), t1 = std::min(motion.end_s(), options.until_s), step = options.sample_step_s;
  const std::int64_t last = static_cast<std::int64_t>(std::floor((t1 - t0) / step + 1e-9));
  // Grid k = 0..last, and the end itself when it is off the grid.
  const std::int64_t grid = last + 1 + (t0 + last * step < t1 - 1e-12 ? 1 : 0);
  auto time_at = [&](std::int64_t k) { return std::min(t1, t0 + static_cast<double>(k) * step); };
  const Joints& reach = impl_->reach;
  // Bound on any body point's displacement from the start to t (m).
  auto path = [&](double t) { return reach.dot(motion.travel(t)); };

  struct Interval {
    double from_s, to_s, lower_m;  // between two evaluations, a lower bound on the clearance
  };
  struct Partial {
    double min_clearance = kInf, min_at = 0.0, certified = kInf, first_collision_s = -1.0;
    std::string min_body, min_other, first_collision;
    std::int64_t evaluations = 0, colliding = 0;
    std::vector<Interval> intervals;
  };
  const std::int64_t per_chunk = std::max<std::int64_t>(1, static_cast<std::int64_t>(options.chunk_s / step));
  const std::int64_t chunks = std::max<std::int64_t>(1, (grid - 1 + per_chunk - 1) / per_chunk);
  std::vector<Partial> partial(static_cast<std::size_t>(chunks));

  tbb::parallel_for(std::int64_t{0}, chunks, [&](std::int64_t chunk) {
    Partial& p = partial[static_cast<std::size_t>(chunk)];
    struct Sample {
      double t, env, self;
      double effective() const { return std::min(env, 0.5 * self); }  // two bodies close in on each other
    };
    auto evaluate = [&](double t) {
      const Clearance c = impl_->clearance(motion.position(t));
      ++p.evaluations;
      if (c.value_m() < p.min_clearance) {
        p.min_clearance = c.value_m();
        p.min_at = t;
        p.min_body = c.body;
        p.min_other = c.other;
      }
      if (c.value_m() <= 0.0) {
        ++p.colliding;
        if (p.first_collision_s < 0.0) {
          p.first_collision_s = t;
          p.first_collision = c.body + " / " + c.other;
        }
      }
      return Sample{t, c.environment_m, c.self_m};
    };
    // Between two evaluations no point moved farther than the path bound δ,
    // so every gap stays above (c_a + c_b − δ) / 2 (self gaps: 2δ). Bisect
    // where that is not yet positive.
    auto certify = [&](auto&& self_call, const Sample& x, const Sample& y, int depth) -> void {
      const double delta = path(y.t) - path(x.t);
      const double bound = std::min(0.5 * (x.env + y.env - delta), 0.5 * (x.self + y.self - 2.0 * delta));
      if (bound > 0.0 || x.env <= 0.0 || y.env <= 0.0 || x.self <= 0.0 || y.self <= 0.0 || depth > 40) {
        p.certified = std::min(p.certified, bound);
        p.intervals.push_back({x.t, y.t, bound});
        return;
      }
      const Sample mid = evaluate(0.5 * (x.t + y.t));
      self_call(self_call, x, mid, depth + 1);
      self_call(self_call, mid, y, depth + 1);
    };
    const std::int64_t k_begin = chunk * per_chunk, k_end = std::min(grid - 1, k_begin + per_chunk);
    std::int64_t k = k_begin;
    Sample at = evaluate(time_at(k));
    while (k < k_end) {
      // The farthest grid sample the bound still covers, at least the next one.
      const double allowance = options.advance_fraction * std::max(0.0, at.effective());
      const double base = path(at.t);
      std::int64_t lo = k + 1, hi = k_end;
      if (path(time_at(lo)) - base <= allowance) {
        while (lo < hi) {
          const std::int64_t mid = lo + (hi - lo + 1) / 2;
          if (path(time_at(mid)) - base <= allowance) {
            lo = mid;
          } else {
            hi = mid - 1;
          }
        }
      }
      const Sample next = evaluate(time_at(lo));
      certify(certify, at, next, 0);
      at = next;
      k = lo;
    }
  });

  RecheckResult r;
  r.min_clearance_m = kInf;
  r.certified_min_m = kInf;
  r.samples = grid;
  for (const Partial& p : partial) {
    r.evaluations += p.evaluations;
    r.colliding_evaluations += p.colliding;
    if (p.min_clearance < r.min_clearance_m) {
      r.min_clearance_m = p.min_clearance;
      r.min_at_s = p.min_at;
      r.min_body = p.min_body;
      r.min_other = p.min_other;
    }
    r.certified_min_m = std::min(r.certified_min_m, p.certified);
    if (p.first_collision_s >= 0.0 && r.first_collision_s < 0.0) {
      r.first_collision_s = p.first_collision_s;
      r.first_collision = p.first_collision;
    }
  }
  // The smallest clearance over the 1 ms samples: an interval whose bound is
  // below the smallest value seen may hide a smaller one, so its samples are
  // evaluated, lowest bound first, until no interval can.
  std::vector<Interval> open;
  for (const Partial& p : partial) open.insert(open.end(), p.intervals.begin(), p.intervals.end());
  std::sort(open.begin(), open.end(), [](const Interval& a, const Interval& b) { return a.lower_m < b.lower_m; });
  for (const Interval& iv : open) {
    if (iv.lower_m >= r.min_clearance_m) break;
    const auto first = static_cast<std::int64_t>(std::floor((iv.from_s - t0) / step)) + 1;
    for (std::int64_t k = first; k < grid && time_at(k) < iv.to_s; ++k) {
      const double t = time_at(k);
      if (t <= iv.from_s) continue;
      const Clearance c = impl_->clearance(motion.position(t));
      ++r.evaluations;
      ++r.refining_evaluations;
      if (c.value_m() <= 0.0) ++r.colliding_evaluations;
      if (c.value_m() < r.min_clearance_m) {
        r.min_clearance_m = c.value_m();
        r.min_at_s = t;
        r.min_body = c.body;
        r.min_other = c.other;
      }
    }
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return r;
}

}  // namespace coverpath::test
