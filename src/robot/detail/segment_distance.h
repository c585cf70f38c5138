#pragma once
// Distance between two 3D segments, for capsule-capsule tests (self-collision
// of the arm). Faster than FCL's GJK for this one case; the tests keep FCL as
// the oracle.

#include <Eigen/Core>

#include <algorithm>

namespace coverpath::detail {

//! Squared distance between segments p0–p1 and q0–q1.
inline double segment_distance_squared(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                                       const Eigen::Vector3d& q1) {
  const Eigen::Vector3d u = p1 - p0, v = q1 - q0, w = p0 - q0;
  const double a = u.dot(u), b = u.dot(v), c = v.dot(v), d = u.dot(w), e = v.dot(w);
  // Minimise |w + s u - t v|² over s, t in [0, 1]: the unconstrained optimum
  // clamped, then each parameter re-optimised against the other, clamped.
  double s = 0.0, t = 0.0;
  const double det = a * c - b * b;
  if (a <= 1e-300 && c <= 1e-300) return w.squaredNorm();
  if (a <= 1e-300) {
    t = std::clamp(e / c, 0.0, 1.0);
  } else if (c <= 1e-300) {
    s = std::clamp(-d / a, 0.0, 1.0);
  } else {
    s = det > 1e-14 * a * c ? std::clamp((b * e - c * d) / det, 0.0, 1.0) : 0.0;
    t = (b * s + e) / c;
    if (t < 0.0) {
      t = 0.0;
      s = std::clamp(-d / a, 0.0, 1.0);
    } else if (t > 1.0) {
      t = 1.0;
      s = std::clamp((b - d) / a, 0.0, 1.0);
    }
  }
  return (w + s * u - t * v).squaredNorm();
}

}  // namespace coverpath::detail
