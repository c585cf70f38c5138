#include "coverpath/robot/trajectory.h"

#include "coverpath/robot/time_optimal.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace coverpath {
namespace {

// Position, velocity and acceleration of the unit trapezoid s at time t.
void profile(const TimedMove& m, double t, double& s, double& ds, double& dds) {
  const double T = m.duration_s, V = m.s_velocity, A = m.s_acceleration;
  if (T <= 0.0 || A <= 0.0) {
    s = t >= T ? 1.0 : 0.0;
    ds = dds = 0.0;
    return;
  }
  const double ta = V / A;  // accelerating phase
  t = std::clamp(t, 0.0, T);
  if (t < ta) {
    s = 0.5 * A * t * t;
    ds = A * t;
    dds = A;
  } else if (t <= T - ta) {
    s = 0.5 * A * ta * ta + V * (t - ta);
    ds = V;
    dds = 0.0;
  } else {
    const double r = T - t;
    s = 1.0 - 0.5 * A * r * r;
    ds = A * r;
    dds = -A;
  }
  if (t >= T) {
    s = 1.0;
    ds = 0.0;
  }
}

}  // namespace

TimedMove time_move(const Joints& from, const Joints& to, const Joints& max_velocity, const Joints& max_acceleration,
                    double start_s) {
  TimedMove m;
  m.from = from;
  m.to = to;
  m.start_s = start_s;
  // s may go no faster than the most constrained joint allows.
  double V = std::numeric_limits<double>::infinity(), A = V;
  for (Eigen::Index j = 0; j < from.size(); ++j) {
    const double d = std::abs(to[j] - from[j]);
    if (d < 1e-15) continue;
    V = std::min(V, max_velocity[j] / d);
    A = std::min(A, max_acceleration[j] / d);
  }
  if (!std::isfinite(V)) return m;  // no motion
  if (V * V / A >= 1.0) {  // triangle: the peak speed is never reached
    V = std::sqrt(A);
    m.duration_s = 2.0 / V;
  } else {
    m.duration_s = 1.0 / V + V / A;
  }
  m.s_velocity = V;
  m.s_acceleration = A;
  return m;
}

JointState sample(const std::vector<TimedMove>& moves, double t) {
  JointState out;
  if (moves.empty()) return out;
  // The move that holds t (the last one starting at or before it).
  auto it = std::upper_bound(moves.begin(), moves.end(), t,
                             [](double value, const TimedMove& m) { return value < m.start_s; });
  const TimedMove& m = it == moves.begin() ? moves.front() : *std::prev(it);
  if (m.path) return m.path->sample(m.path_start_s + std::clamp(t - m.start_s, 0.0, m.duration_s));
  double s = 0, ds = 0, dds = 0;
  profile(m, t - m.start_s, s, ds, dds);
  const Joints delta = m.to - m.from;
  out.position = m.from + delta * s;
  out.velocity = delta * ds;
  out.acceleration = delta * dds;
  return out;
}

std::vector<double> sample_times(const std::vector<TimedMove>& moves, double max_gap_s) {
  std::vector<double> times;
  for (const TimedMove& m : moves) {
    std::vector<double> corners{0.0, m.duration_s};
    if (m.path) {  // its knots within the stretch
      const std::vector<double>& knots = m.path->knots();
      for (auto k = std::upper_bound(knots.begin(), knots.end(), m.path_start_s + 1e-12);
           k != knots.end() && *k < m.path_start_s + m.duration_s - 1e-12; ++k) {
        corners.push_back(*k - m.path_start_s);
      }
      std::sort(corners.begin(), corners.end());
    } else if (m.s_acceleration > 0.0) {
      const double ta = std::min(m.s_velocity / m.s_acceleration, 0.5 * m.duration_s);
      corners.insert(corners.begin() + 1, {ta, m.duration_s - ta});
    }
    for (std::size_t c = 0; c + 1 < corners.size(); ++c) {
      const double span = corners[c + 1] - corners[c];
      const int pieces = std::max(1, static_cast<int>(std::ceil(span / max_gap_s - 1e-9)));
      for (int k = 0; k < pieces; ++k) times.push_back(m.start_s + corners[c] + span * k / pieces);
    }
  }
  if (!moves.empty()) times.push_back(moves.back().start_s + moves.back().duration_s);
  // Equal times (zero-length phases) appear once.
  times.erase(std::unique(times.begin(), times.end(), [](double a, double b) { return std::abs(a - b) < 1e-12; }),
              times.end());
  return times;
}

std::vector<TimedMove> time_program(const std::vector<std::vector<Joints>>& legs,
                                    const std::vector<std::int32_t>& viewpoints, const Joints& max_velocity,
                                    const Joints& max_acceleration, double dwell_s) {
  std::vector<TimedMove> moves;
  double t = 0.0;
  for (std::size_t leg = 0; leg < legs.size(); ++leg) {
    for (std::size_t w = 1; w < legs[leg].size(); ++w) {
      TimedMove move = time_move(legs[leg][w - 1], legs[leg][w], max_velocity, max_acceleration, t);
      t += move.duration_s;
      moves.push_back(move);
    }
    if (leg < viewpoints.size()) {
      TimedMove dwell;
      dwell.from = dwell.to = legs[leg].back();
      dwell.start_s = t;
      dwell.duration_s = dwell_s;
      dwell.viewpoint = viewpoints[leg];
      t += dwell_s;
      moves.push_back(dwell);
    }
  }
  return moves;
}

}  // namespace coverpath
