#include "coverpath/robot/time_optimal.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace coverpath {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

BlendedPath::BlendedPath(const std::vector<Joints>& waypoints, double max_deviation_rad)
    : BlendedPath(waypoints, std::vector<double>(waypoints.size(), max_deviation_rad), {}) {}

BlendedPath::BlendedPath(const std::vector<Joints>& given, const std::vector<double>& deviation,
                         const std::vector<char>& through) {
  if (!given.empty()) dof_ = given.front().size();
  // Repeated waypoints merge: the smallest deviation, through if any is.
  std::vector<Joints> w;
  std::vector<double> dev;
  std::vector<char> thr;
  std::vector<std::size_t> first, last, merged(given.size(), 0);
  for (std::size_t g = 0; g < given.size(); ++g) {
    const bool must = !through.empty() && through[g];
    if (w.empty() || (given[g] - w.back()).norm() > 1e-12) {
      w.push_back(given[g]);
      dev.push_back(deviation[g]);
      thr.push_back(must);
      first.push_back(g);
      last.push_back(g);
    } else {
      dev.back() = std::min(dev.back(), deviation[g]);
      thr.back() = static_cast<char>(thr.back() || must);
      last.back() = g;
    }
    merged[g] = w.size() - 1;
  }
  breaks_.push_back(0.0);
  waypoint_s_.assign(given.size(), 0.0);
  if (w.size() < 2) {
    sharp_.push_back(0.0);
    return;
  }
  const std::size_t n = w.size();
  // A corner at p between its neighbours: its blend's cut l before and after
  // p (0: sharp), and how far the blend's middle passes from p.
  struct Corner {
    Joints in, out;  // unit directions into and out of the corner
    double turn = 0.0, cut = 0.0, offset = 0.0;
  };
  auto corner = [&](const Joints& before, const Joints& p, const Joints& after, double most) {
    Corner c;
    c.in = (p - before).normalized();
    c.out = (after - p).normalized();
    c.turn = std::acos(std::clamp(c.in.dot(c.out), -1.0, 1.0));
    if (c.turn < 1e-9 || most <= 0.0 || c.turn > M_PI - 1e-6) return c;  // straight on, no blend, or a reversal: sharp
    const double half = 0.5 * c.turn;
    c.cut = std::min({0.5 * (p - before).norm(), 0.5 * (after - p).norm(), most * std::sin(half) / (1.0 - std::cos(half))});
    c.offset = c.cut * std::tan(0.5 * half);  // r (1/cos(half) − 1) with r = cut / tan(half)
    return c;
  };
  // The virtual corners: a through corner's moves out along its bisector by
  // its blend's offset, so that the blend's middle lands on the waypoint.
  std::vector<Joints> p = w;
  std::vector<char> settled(n, 1);
  bool any_through = false;
  for (std::size_t i = 1; i + 1 < n; ++i) any_through = any_through || (thr[i] && dev[i] > 0.0);
  if (any_through) {
    double moved = 1.0;
    for (int it = 0; it < 100 && moved > 1e-13; ++it) {
      moved = 0.0;
      for (std::size_t i = 1; i + 1 < n; ++i) {
        if (!thr[i] || dev[i] <= 0.0) continue;
        const Corner c = corner(p[i - 1], p[i], p[i + 1], dev[i]);
        const Joints q = c.cut > 0.0 ? Joints(w[i] + c.offset * (c.in - c.out).normalized()) : w[i];
        moved = std::max(moved, (q - p[i]).norm());
        p[i] = q;
      }
    }
    for (std::size_t i = 1; i + 1 < n; ++i) {
      if (!thr[i] || dev[i] <= 0.0) continue;
      const Corner c = corner(p[i - 1], p[i], p[i + 1], dev[i]);
      const Joints middle = c.cut > 0.0 ? Joints(p[i] - c.offset * (c.in - c.out).normalized()) : p[i];
      if ((middle - w[i]).norm() > 1e-12) settled[i] = 0;
    }
    // An unsettled corner stays sharp at its waypoint (its neighbours' lines then run to it).
    for (std::size_t i = 1; i + 1 < n; ++i) {
      if (!settled[i]) {
        p[i] = w[i];
        dev[i] = 0.0;
      }
    }
  }
  std::vector<Corner> corners(n);
  for (std::size_t i = 1; i + 1 < n; ++i) corners[i] = corner(p[i - 1], p[i], p[i + 1], dev[i]);
  // A through corner whose blend misses its waypoint on the corners as built
  // (its neighbours moved after it settled, or one was made sharp here) is
  // made sharp for good and its neighbours' blends are redone, until every
  // through blend passes its waypoint: each round sharpens one more corner.
  for (bool again = true; again;) {
    again = false;
    for (std::size_t i = 1; i + 1 < n; ++i) {
      const Corner& c = corners[i];
      if (!thr[i] || c.cut <= 0.0) continue;
      if ((p[i] - c.offset * (c.in - c.out).normalized() - w[i]).norm() <= 1e-12) continue;
      dev[i] = 0.0;
      corners[i] = Corner{};
      p[i] = w[i];
      for (std::size_t k : {i - 1, i + 1})
        if (k > 0 && k + 1 < n) corners[k] = corner(p[k - 1], p[k], p[k + 1], dev[k]);
      again = true;
    }
  }
  std::vector<double> at(n, 0.0);  // per corner: s at it (the blend's middle)
  auto add = [&](Piece piece, std::size_t from, std::size_t to) {
    piece.start = length_;
    piece.first = from;
    piece.last = to;
    length_ += piece.length;
    pieces_.push_back(piece);
    breaks_.push_back(length_);
  };
  sharp_.push_back(0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Joints u = (p[i + 1] - p[i]).normalized();
    Piece line;
    line.p = p[i] + corners[i].cut * u;
    line.u = u;
    line.length = (p[i + 1] - p[i]).norm() - corners[i].cut - corners[i + 1].cut;
    if (line.length > 1e-15) add(line, first[i], last[i + 1]);
    if (i + 2 == n) break;
    const Corner& c = corners[i + 1];
    if (c.cut <= 0.0) {
      sharp_.push_back(length_);
      at[i + 1] = length_;
      continue;
    }
    // The blend in two halves, meeting at its middle.
    const double half = 0.5 * c.turn;
    Piece arc;
    arc.arc = true;
    arc.r = c.cut / std::tan(half);
    arc.c = p[i + 1] + (c.out - c.in).normalized() * (arc.r / std::cos(half));
    arc.x = (p[i + 1] - c.cut * c.in - arc.c) / arc.r;
    arc.y = c.in;
    arc.length = arc.r * half;
    add(arc, first[i + 1], last[i + 1]);
    at[i + 1] = length_;
    const Joints x = arc.x, y = arc.y;
    arc.x = x * std::cos(half) + y * std::sin(half);
    arc.y = -x * std::sin(half) + y * std::cos(half);
    add(arc, first[i + 1], last[i + 1]);
    ++blends_;
  }
  at[n - 1] = length_;
  sharp_.push_back(length_);
  for (std::size_t g = 0; g < given.size(); ++g) waypoint_s_[g] = at[merged[g]];
}

std::vector<BlendedPath::Span> BlendedPath::spans() const {
  std::vector<Span> out;
  out.reserve(pieces_.size());
  for (const Piece& piece : pieces_) out.push_back({piece.start, piece.start + piece.length, piece.first, piece.last, piece.arc});
  return out;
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
  if (pieces_.empty()) return Joints::Zero(dof_);
  const Piece& p = pieces_[piece_at(s, false)];
  const double d = std::clamp(s - p.start, 0.0, p.length);
  if (!p.arc) return p.p + d * p.u;
  const double th = d / p.r;
  return p.c + p.r * (p.x * std::cos(th) + p.y * std::sin(th));
}

Joints BlendedPath::tangent(double s, bool left) const {
  if (pieces_.empty()) return Joints::Zero(dof_);
  const Piece& p = pieces_[piece_at(s, left)];
  if (!p.arc) return p.u;
  const double th = std::clamp(s - p.start, 0.0, p.length) / p.r;
  return -p.x * std::sin(th) + p.y * std::cos(th);
}

Joints BlendedPath::curvature(double s, bool left) const {
  if (pieces_.empty()) return Joints::Zero(dof_);
  const Piece& p = pieces_[piece_at(s, left)];
  if (!p.arc) return Joints::Zero(dof_);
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
    knots_.assign(1, 0.0);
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
    for (Eigen::Index j = 0; j < v.size(); ++j) {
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
    for (Eigen::Index j = 0; j < a.size(); ++j) {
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
    // At a stop (the path's end, a sharp corner) the speed is exactly 0,
    // not the rounding of x + 2hu.
    x_[i + 1] = cap[i + 1] == 0.0 ? 0.0 : std::max(0.0, x_[i] + 2.0 * h * u);
    u_[i] = (x_[i + 1] - x_[i]) / (2.0 * h);
  }
  times_.assign(N + 1, 0.0);
  for (std::size_t i = 0; i < N; ++i) {
    const double h = s_[i + 1] - s_[i];
    const double speeds = std::sqrt(x_[i]) + std::sqrt(x_[i + 1]);
    times_[i + 1] = times_[i] + (speeds > 0.0 ? 2.0 * h / speeds : 0.0);
  }
  find_knots(max_acceleration);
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

double TimedPath::time_at(double s) const {
  if (s_.size() < 2) return 0.0;
  const auto it = std::upper_bound(s_.begin(), s_.end(), s);
  std::size_t i = it == s_.begin() ? 0 : static_cast<std::size_t>(it - s_.begin()) - 1;
  if (i >= u_.size()) return times_.back();
  const double d = s - s_[i];
  if (d <= 0.0) return times_[i];
  // s_i + v0 τ + u τ²/2 = s, the smaller root (as a stable quotient).
  const double v0 = std::sqrt(x_[i]), disc = std::max(0.0, x_[i] + 2.0 * u_[i] * d);
  const double denominator = v0 + std::sqrt(disc);
  const double tau = denominator > 0.0 ? 2.0 * d / denominator : 0.0;
  return std::min(times_[i + 1], times_[i] + tau);
}

void TimedPath::find_knots(const Joints& max_acceleration) {
  // Greedy: from each knot, the farthest grid point such that one constant
  // acceleration between the two (the velocity change over the time) keeps
  // every grid point in between within kTolerance of the path, and within
  // kAccelerationShare of each joint's limit of the path's acceleration.
  // Straight pieces at constant path acceleration fit whole; a blend takes
  // about 20 knots per radian it turns the acceleration through.
  constexpr double kTolerance = 1e-6;          // rad on every joint: under a micrometre at the nozzle
  constexpr double kAccelerationShare = 0.05;  // of each joint's limit
  knots_.clear();
  if (times_.empty()) return;
  const std::size_t n = s_.size();
  std::vector<Joints> q(n), v(n), start(n), end(n);  // per interval: the acceleration at its start and end
  for (std::size_t i = 0; i < n; ++i) {
    q[i] = path_.position(s_[i]);
    v[i] = path_.tangent(s_[i]) * std::sqrt(x_[i]);
    if (i + 1 < n) {
      start[i] = path_.tangent(s_[i]) * u_[i] + path_.curvature(s_[i]) * x_[i];
      end[i] = path_.tangent(s_[i + 1], true) * u_[i] + path_.curvature(s_[i + 1], true) * x_[i + 1];
    }
  }
  const Joints slack = kAccelerationShare * max_acceleration;
  auto fits = [&](std::size_t i, std::size_t j) {
    const double span = times_[j] - times_[i];
    if (!(span > 0.0)) return true;
    const Joints a = (v[j] - v[i]) / span;
    for (std::size_t k = i; k < j; ++k) {
      if (((a - start[k]).cwiseAbs() - slack).maxCoeff() > 0.0 || ((a - end[k]).cwiseAbs() - slack).maxCoeff() > 0.0) {
        return false;
      }
      const double tau = times_[k + 1] - times_[i];
      if ((q[i] + v[i] * tau + 0.5 * a * tau * tau - q[k + 1]).cwiseAbs().maxCoeff() > kTolerance) return false;
    }
    return true;
  };
  std::size_t i = 0;
  knots_.push_back(times_[0]);
  while (i + 1 < n) {
    // Galloping, then bisecting: O(L log L) for a knot L grid points on.
    std::size_t good = i + 1, step = 1;
    while (good + step < n && fits(i, good + step)) {
      good += step;
      step *= 2;
    }
    std::size_t bad = std::min(good + step, n);  // n: past the end
    while (bad - good > 1) {
      const std::size_t mid = good + (bad - good) / 2;
      (fits(i, mid) ? good : bad) = mid;
    }
    knots_.push_back(times_[good]);
    i = good;
  }
}

}  // namespace coverpath
