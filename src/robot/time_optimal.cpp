#include "coverpath/robot/time_optimal.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace coverpath {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

BlendedPath::BlendedPath(const std::vector<Joints>& given, double max_deviation_rad) {
  std::vector<Joints> w;
  for (const Joints& q : given) {
    if (w.empty() || (q - w.back()).norm() > 1e-12) w.push_back(q);
  }
  breaks_.push_back(0.0);
  if (w.size() < 2) {
    sharp_.push_back(0.0);
    return;
  }
  // Per interior corner: how far before and after it its blend starts and
  // ends (0: sharp), and the blend itself.
  const std::size_t n = w.size();
  std::vector<double> cut(n, 0.0);
  std::vector<Piece> blends(n);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Joints in = (w[i] - w[i - 1]).normalized(), out = (w[i + 1] - w[i]).normalized();
    const double turn = std::acos(std::clamp(in.dot(out), -1.0, 1.0));  // the change of direction
    if (turn < 1e-9 || max_deviation_rad <= 0.0 || turn > M_PI - 1e-6) continue;  // straight on, or no blend / a reversal: sharp
    const double half = 0.5 * turn;
    double l = std::min(0.5 * (w[i] - w[i - 1]).norm(), 0.5 * (w[i + 1] - w[i]).norm());
    l = std::min(l, max_deviation_rad * std::sin(half) / (1.0 - std::cos(half)));
    Piece b;
    b.arc = true;
    b.r = l / std::tan(half);
    b.c = w[i] + (out - in).normalized() * (b.r / std::cos(half));
    b.x = (w[i] - l * in - b.c) / b.r;
    b.y = in;
    b.length = b.r * turn;
    cut[i] = l;
    blends[i] = b;
  }
  auto add = [&](Piece p) {
    p.start = length_;
    length_ += p.length;
    pieces_.push_back(p);
    breaks_.push_back(length_);
  };
  sharp_.push_back(0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Joints u = (w[i + 1] - w[i]).normalized();
    Piece line;
    line.p = w[i] + cut[i] * u;
    line.u = u;
    line.length = (w[i + 1] - w[i]).norm() - cut[i] - cut[i + 1];
    if (line.length > 1e-15) add(line);
    if (i + 1 < n - 1) {
      if (cut[i + 1] > 0.0) {
        add(blends[i + 1]);
      } else {
        sharp_.push_back(length_);
      }
    }
  }
  sharp_.push_back(length_);
}

std::size_t BlendedPath::piece_at(double s, bool left) const {
  if (pieces_.empty()) return 0;
  // The last piece starting at or before s (before s when `left` at a break).
  std::size_t k = static_cast<std::size_t>(
      std::upper_bound(pieces_.begin(), pieces_.end(), s, [](double v, const Piece& p) { return v < p.start; }) -
      pieces_.begin());
  k = k == 0 ? 0 : k - 1;
  if (left && k > 0 && s <= pieces_[k].start) --k;
  return k;
}

Joints BlendedPath::position(double s) const {
  if (pieces_.empty()) return Joints::Zero();
  const Piece& p = pieces_[piece_at(s, false)];
  const double d = std::clamp(s - p.start, 0.0, p.length);
  if (!p.arc) return p.p + d * p.u;
  const double th = d / p.r;
  return p.c + p.r * (p.x * std::cos(th) + p.y * std::sin(th));
}

Joints BlendedPath::tangent(double s, bool left) const {
  if (pieces_.empty()) return Joints::Zero();
  const Piece& p = pieces_[piece_at(s, left)];
  if (!p.arc) return p.u;
  const double th = std::clamp(s - p.start, 0.0, p.length) / p.r;
  return -p.x * std::sin(th) + p.y * std::cos(th);
}

Joints BlendedPath::curvature(double s, bool left) const {
  if (pieces_.empty()) return Joints::Zero();
  const Piece& p = pieces_[piece_at(s, left)];
  if (!p.arc) return Joints::Zero();
  const double th = std::clamp(s - p.start, 0.0, p.length) / p.r;
  return -(p.x * std::cos(th) + p.y * std::sin(th)) / p.r;
}

TimedPath::TimedPath(BlendedPath path, const Joints& max_velocity, const Joints& max_acceleration, double step_rad,
                     double margin)
    : path_(std::move(path)) {
  const Joints v = max_velocity * margin, a = max_acceleration * margin;
  const double length = path_.length();
  // The grid: every break, and in between at most step_rad apart (a hundredth
  // of a radian of turn on a blend).
  const std::vector<double>& breaks = path_.breaks();
  s_.push_back(0.0);
  for (std::size_t b = 0; b + 1 < breaks.size(); ++b) {
    const double from = breaks[b], to = breaks[b + 1];
    const Joints k = path_.curvature(0.5 * (from + to));
    const double radius = k.norm() > 0.0 ? 1.0 / k.norm() : kInf;
    const double h = std::min(step_rad, 0.01 * radius);
    const int count = std::max(1, static_cast<int>(std::ceil((to - from) / h)));
    for (int i = 1; i <= count; ++i) s_.push_back(from + (to - from) * i / count);
  }
  if (length <= 0.0) {
    s_.assign(1, 0.0);
    x_.assign(1, 0.0);
    times_.assign(1, 0.0);
    return;
  }
  const std::size_t N = s_.size() - 1;
  // Per grid point: the right-hand derivatives (of the interval starting
  // there) and the left-hand ones (of the interval ending there).
  std::vector<Joints> tr(N + 1), kr(N + 1), tl(N + 1), kl(N + 1);
  for (std::size_t i = 0; i <= N; ++i) {
    tr[i] = path_.tangent(s_[i]);
    kr[i] = path_.curvature(s_[i]);
    tl[i] = path_.tangent(s_[i], true);
    kl[i] = path_.curvature(s_[i], true);
  }
  // The largest speed² each point allows: the speed limits on both sides,
  // and stopped at the ends and at sharp corners.
  std::vector<double> cap(N + 1, kInf);
  for (std::size_t i = 0; i <= N; ++i) {
    for (int j = 0; j < 6; ++j) {
      for (const double d : {tr[i][j], tl[i][j]}) {
        if (std::abs(d) > 1e-12) cap[i] = std::min(cap[i], v[j] * v[j] / (d * d));
      }
      // Curvature alone at zero path acceleration.
      for (const double k : {kr[i][j], kl[i][j]}) {
        if (std::abs(k) > 1e-12) cap[i] = std::min(cap[i], a[j] / std::abs(k));
      }
    }
  }
  for (const double corner : path_.sharp_corners()) {
    const auto at = std::lower_bound(s_.begin(), s_.end(), corner - 1e-12) - s_.begin();
    if (static_cast<std::size_t>(at) <= N) cap[static_cast<std::size_t>(at)] = 0.0;
  }
  cap[0] = cap[N] = 0.0;
  // Interval i with speed² x at its start: the path accelerations u that
  // keep every joint's limit at both ends (x + 2hu at the end).
  auto bounds = [&](std::size_t i, double x, double& lo, double& hi) {
    const double h = s_[i + 1] - s_[i];
    lo = -kInf;
    hi = kInf;
    auto limit = [&](double coef, double rest, double amax) {  // |coef·u + rest| ≤ amax
      if (std::abs(coef) < 1e-12) {
        if (std::abs(rest) > amax) lo = kInf, hi = -kInf;
        return;
      }
      double l = (-amax - rest) / coef, r = (amax - rest) / coef;
      if (l > r) std::swap(l, r);
      lo = std::max(lo, l);
      hi = std::min(hi, r);
    };
    for (int j = 0; j < 6; ++j) {
      limit(tr[i][j], kr[i][j] * x, a[j]);
      // At the end: t·u + k·(x + 2hu) = (t + 2hk)·u + k·x.
      limit(tl[i + 1][j] + 2.0 * h * kl[i + 1][j], kl[i + 1][j] * x, a[j]);
    }
  };
  // Backwards: the largest speed² at each point from which the end is still reachable.
  std::vector<double> reach(N + 1, 0.0);
  for (std::size_t i = N; i-- > 0;) {
    const double h = s_[i + 1] - s_[i];
    auto feasible = [&](double x) {
      double lo, hi;
      bounds(i, x, lo, hi);
      lo = std::max(lo, -x / (2.0 * h));
      hi = std::min(hi, (reach[i + 1] - x) / (2.0 * h));
      return lo <= hi;
    };
    double good = 0.0, bad = cap[i];
    if (std::isfinite(bad) && feasible(bad)) {
      good = bad;
    } else {
      if (!std::isfinite(bad)) bad = reach[i + 1] + 1e3;  // no cap: at most what the next point allows plus a wide margin
      if (feasible(bad)) {
        good = bad;
      } else {
        for (int it = 0; it < 80 && bad - good > 1e-12 * (1.0 + bad); ++it) {
          const double mid = 0.5 * (good + bad);
          (feasible(mid) ? good : bad) = mid;
        }
      }
    }
    reach[i] = good;
  }
  // Forwards: the greatest acceleration that stays reachable.
  x_.assign(N + 1, 0.0);
  u_.assign(N, 0.0);
  for (std::size_t i = 0; i < N; ++i) {
    const double h = s_[i + 1] - s_[i];
    double lo, hi;
    bounds(i, x_[i], lo, hi);
    double u = std::min(hi, (reach[i + 1] - x_[i]) / (2.0 * h));
    u = std::max(u, std::max(lo, -x_[i] / (2.0 * h)));
    x_[i + 1] = std::max(0.0, x_[i] + 2.0 * h * u);
    u_[i] = (x_[i + 1] - x_[i]) / (2.0 * h);
  }
  times_.assign(N + 1, 0.0);
  for (std::size_t i = 0; i < N; ++i) {
    const double h = s_[i + 1] - s_[i];
    const double speeds = std::sqrt(x_[i]) + std::sqrt(x_[i + 1]);
    times_[i + 1] = times_[i] + (speeds > 0.0 ? 2.0 * h / speeds : 0.0);
  }
}

JointState TimedPath::sample(double t) const {
  JointState out;
  if (s_.size() < 2) {
    out.position = path_.position(0.0);
    return out;
  }
  t = std::clamp(t, 0.0, duration());
  std::size_t i = static_cast<std::size_t>(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin());
  i = std::min(i == 0 ? 0 : i - 1, u_.size() - 1);
  const double tau = t - times_[i];
  const double v0 = std::sqrt(x_[i]);
  const double s = std::min(s_[i + 1], s_[i] + v0 * tau + 0.5 * u_[i] * tau * tau);
  const double sd = std::max(0.0, v0 + u_[i] * tau);
  out.position = path_.position(s);
  const Joints d = path_.tangent(s), k = path_.curvature(s);
  out.velocity = d * sd;
  out.acceleration = d * u_[i] + k * sd * sd;
  return out;
}

}  // namespace coverpath
