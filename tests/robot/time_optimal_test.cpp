// Time-optimal motion along a blended path (issue 15), against known
// answers: a straight line takes the analytic bang-bang (or trapezoid) time,
// a sharp corner stops, and a blended corner is quicker and keeps every
// limit at a 1 ms resampling.
#include "coverpath/robot/time_optimal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace coverpath {
namespace {

const Joints kSpeed = (Joints(6) << M_PI, M_PI, M_PI, 2 * M_PI, 2 * M_PI, 2 * M_PI).finished();
const Joints kAccel = Joints::Constant(6, 4.0);

// Every joint inside its limits (times `slack`) at every millisecond, the
// motion continuous, from `from` at rest to `to` at rest.
void expect_within_limits(const TimedPath& timed, const Joints& from, const Joints& to, double slack) {
  const double end = timed.duration();
  EXPECT_NEAR((timed.sample(0.0).position - from).norm(), 0.0, 1e-9);
  EXPECT_NEAR((timed.sample(end).position - to).norm(), 0.0, 1e-9);
  EXPECT_NEAR(timed.sample(0.0).velocity.norm(), 0.0, 1e-9);
  EXPECT_LT(timed.sample(end).velocity.norm(), 1e-2);
  Joints previous = from;
  for (double t = 0.0; t <= end; t += 0.001) {
    const JointState s = timed.sample(t);
    for (int j = 0; j < 6; ++j) {
      ASSERT_LE(std::abs(s.velocity[j]), kSpeed[j] * slack) << "joint " << j << " at " << t;
      ASSERT_LE(std::abs(s.acceleration[j]), kAccel[j] * slack) << "joint " << j << " at " << t;
    }
    ASSERT_LE((s.position - previous).cwiseAbs().maxCoeff(), kSpeed.maxCoeff() * 0.001 * slack + 1e-9) << t;
    previous = s.position;
  }
}

TEST(TimeOptimal, AStraightLineTakesTheAnalyticTime) {
  const Joints a = Joints::Zero(6);
  for (const double d : {0.2, 1.0, 4.0}) {  // bang-bang, and (4 rad) a cruise at the speed limit
    Joints b = a;
    b[0] = d;
    b[3] = 0.5 * d;
    const TimedPath timed(BlendedPath({a, b}, 0.05), kSpeed, kAccel, 1e-3, 1.0);
    const double analytic = time_move(a, b, kSpeed, kAccel, 0.0).duration_s;
    EXPECT_NEAR(timed.duration(), analytic, 2e-3 * analytic) << d;
    expect_within_limits(timed, a, b, 1.0 + 1e-6);
  }
}

// An L in joint space: with no deviation allowed the motion stops at the
// corner, and takes the two straight moves' time; blended within 0.05 rad it
// is quicker, passes within 0.05 rad of the corner, and keeps every limit.
TEST(TimeOptimal, ASharpCornerStopsAndABlendedOneIsQuicker) {
  const Joints a = Joints::Zero(6);
  Joints corner = a, b = a;
  corner[0] = 0.8;
  b[0] = 0.8;
  b[1] = 0.6;
  const TimedPath sharp(BlendedPath({a, corner, b}, 0.0), kSpeed, kAccel, 1e-3, 1.0);
  const double two_moves = time_move(a, corner, kSpeed, kAccel, 0.0).duration_s +
                           time_move(corner, b, kSpeed, kAccel, 0.0).duration_s;
  EXPECT_NEAR(sharp.duration(), two_moves, 2e-3 * two_moves);
  // At rest at the corner: the slowest moment is there.
  double at_corner = 1e9, speed_there = 1e9;
  for (double t = 0.0; t <= sharp.duration(); t += 1e-4) {
    const JointState s = sharp.sample(t);
    const double d = (s.position - corner).norm();
    if (d < at_corner) at_corner = d, speed_there = s.velocity.norm();
  }
  EXPECT_LT(at_corner, 1e-4);
  EXPECT_LT(speed_there, 0.05);
  expect_within_limits(sharp, a, b, 1.0 + 1e-6);

  const TimedPath blended(BlendedPath({a, corner, b}, 0.05), kSpeed, kAccel);
  EXPECT_LT(blended.duration(), 0.95 * sharp.duration());
  double closest = 1e9;
  for (double s = 0.0; s <= blended.path().length(); s += 1e-4) {
    closest = std::min(closest, (blended.path().position(s) - corner).norm());
  }
  EXPECT_LE(closest, 0.05 + 1e-9);
  EXPECT_GT(closest, 0.01) << "it does round the corner";
  expect_within_limits(blended, a, b, 1.0);
}

// A detour's chain of via-points (retract, cross, approach): blended, it is
// quicker than stopping at each, within the limits.
TEST(TimeOptimal, AChainOfViaPointsBlendsWithinTheLimits) {
  std::vector<Joints> via(5, Joints::Zero(6));
  via[1] << 0.1, -0.3, 0.4, 0.0, 0.2, 0.0;
  via[2] << 0.9, -0.4, 0.5, 0.3, 0.2, 0.0;
  via[3] << 1.2, 0.1, 0.2, 0.3, -0.4, 0.0;
  via[4] << 1.3, 0.2, 0.0, 0.4, -0.4, 0.0;
  double stops = 0.0;
  for (std::size_t k = 1; k < via.size(); ++k) stops += time_move(via[k - 1], via[k], kSpeed, kAccel, 0.0).duration_s;
  const TimedPath sharp(BlendedPath(via, 0.0), kSpeed, kAccel, 1e-3, 1.0);
  EXPECT_NEAR(sharp.duration(), stops, 2e-3 * stops);
  const TimedPath blended(BlendedPath(via, 0.1), kSpeed, kAccel);
  EXPECT_LT(blended.duration(), 0.9 * stops);
  expect_within_limits(blended, via.front(), via.back(), 1.0);
  // Every sharp corner is a break of the path; a blended path has only its ends.
  EXPECT_EQ(BlendedPath(via, 0.0).sharp_corners().size(), 5u);
  EXPECT_EQ(BlendedPath(via, 0.1).sharp_corners().size(), 2u);
}

// Through corners (a viewpoint passed with no dwell): the path goes exactly
// through each, at the blend's middle, with a continuous tangent; the
// straight pieces move out by at most the deviation; quicker than stopping.
TEST(TimeOptimal, AThroughCornerPassesItsWaypointWithoutStopping) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Joints> via(7, Joints::Zero(6));
  for (std::size_t k = 1; k < via.size(); ++k) {
    for (int j = 0; j < 6; ++j) via[k][j] = via[k - 1][j] + 0.4 * u(rng);
  }
  std::vector<double> deviation(via.size(), 0.08);
  std::vector<char> through(via.size(), 1);
  through[3] = 0;  // one plain via-point among them
  const BlendedPath path(via, deviation, through);
  EXPECT_EQ(path.blends(), via.size() - 2);
  EXPECT_EQ(path.sharp_corners().size(), 2u);
  for (std::size_t k = 1; k + 1 < via.size(); ++k) {
    const double s = path.waypoint_s(k);
    if (through[k]) {
      EXPECT_LE((path.position(s) - via[k]).norm(), 1e-11) << k;
    } else {
      EXPECT_GT((path.position(s) - via[k]).norm(), 1e-4) << "a via-point is cut";
      EXPECT_LE((path.position(s) - via[k]).norm(), 0.08 + 1e-12);
    }
    EXPECT_LE((path.tangent(s, true) - path.tangent(s)).norm(), 1e-9) << "C1 at " << k;
  }
  EXPECT_NEAR((path.position(0.0) - via.front()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((path.position(path.length()) - via.back()).norm(), 0.0, 1e-12);
  // Every point of the path within its corners' deviation of the polyline
  // (twice: a piece between two moved corners moves with both).
  auto polyline_distance = [&](const Joints& q) {
    double best = 1e9;
    for (std::size_t k = 1; k < via.size(); ++k) {
      const Joints d = via[k] - via[k - 1];
      const double t = std::clamp((q - via[k - 1]).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (via[k - 1] + t * d - q).norm());
    }
    return best;
  };
  for (double s = 0.0; s <= path.length(); s += 1e-3) EXPECT_LE(polyline_distance(path.position(s)), 2 * 0.08 + 1e-9);
  double stops = 0.0;
  for (std::size_t k = 1; k < via.size(); ++k) stops += time_move(via[k - 1], via[k], kSpeed, kAccel, 0.0).duration_s;
  const TimedPath timed(path, kSpeed, kAccel);
  EXPECT_LT(timed.duration(), 0.85 * stops);  // 0.80 on these corners
  expect_within_limits(timed, via.front(), via.back(), 1.0);
  // The times at the waypoints increase, and the motion is there then, moving.
  double previous = 0.0;
  for (std::size_t k = 1; k + 1 < via.size(); ++k) {
    if (!through[k]) continue;
    const double t = timed.time_at(path.waypoint_s(k));
    EXPECT_GT(t, previous);
    previous = t;
    EXPECT_LE((timed.sample(t).position - via[k]).norm(), 1e-9) << k;
    EXPECT_GT(timed.sample(t).velocity.norm(), 0.1) << "it does not stop at " << k;
  }
}

// The knots a trajectory is published at: one constant acceleration between
// two (the velocity change over the time) stays within 1e-6 rad of the
// motion at every millisecond, and a straight move needs only its corners.
TEST(TimeOptimal, KnotsReproduceTheMotionUnderConstantAcceleration) {
  std::vector<Joints> via(4, Joints::Zero(6));
  via[1] << 0.6, -0.3, 0.4, 0.0, 0.2, 0.0;
  via[2] << 0.9, -0.4, 0.9, 0.3, 0.2, 0.0;
  via[3] << 1.2, 0.1, 0.2, 0.3, -0.4, 0.0;
  const TimedPath timed(BlendedPath(via, 0.1), kSpeed, kAccel);
  const std::vector<double>& knots = timed.knots();
  ASSERT_GE(knots.size(), 2u);
  EXPECT_EQ(knots.front(), 0.0);
  EXPECT_EQ(knots.back(), timed.duration());
  EXPECT_LT(knots.size(), timed.times().size() / 4);
  for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
    const JointState a = timed.sample(knots[k]), b = timed.sample(knots[k + 1]);
    const double span = knots[k + 1] - knots[k];
    ASSERT_GT(span, 0.0);
    const Joints accel = (b.velocity - a.velocity) / span;
    for (double tau = 0.0; tau <= span; tau += 1e-3) {
      const Joints model = a.position + a.velocity * tau + 0.5 * accel * tau * tau;
      ASSERT_LE((model - timed.sample(knots[k] + tau).position).cwiseAbs().maxCoeff(), 1.5e-6) << knots[k] + tau;
    }
  }
  Joints b = Joints::Zero(6);
  b[0] = 1.0;
  EXPECT_LE(TimedPath(BlendedPath({Joints::Zero(6), b}, 0.1), kSpeed, kAccel).knots().size(), 5u);
}

}  // namespace
}  // namespace coverpath
