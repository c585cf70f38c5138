#pragma once
//! \file trajectory.h
//! Time parameterisation of a joint-space path: a stop at every waypoint and,
//! between waypoints, one joint-synchronised trapezoidal velocity profile
//! under the speed and acceleration limits (every joint starts and ends
//! together, on the straight joint-space segment the collision checks used),
//! plus a dwell at each viewpoint.

#include "coverpath/robot/kinematics.h"

#include <memory>
#include <vector>

namespace coverpath {

class TimedPath;

//! One piece of a timed path: a straight joint-space move (or a dwell when
//! from == to) along q(t) = from + (to − from)·s(t − start); or, with
//! `path`, the stretch of a time-optimal blended motion (time_optimal.h)
//! from its time `path_start_s` on, from and to then its ends.
struct TimedMove {
  Joints from, to;  //!< the arm's dof() values each
  double start_s = 0.0, duration_s = 0.0;
  double s_velocity = 0.0, s_acceleration = 0.0;  //!< the trapezoid of s ∈ [0, 1] (peak ds/dt, |d²s/dt²|)
  std::int32_t viewpoint = -1;                     //!< for a dwell: the cluster id; -1 otherwise
  std::shared_ptr<const TimedPath> path;           //!< shared by the stretches of one motion
  double path_start_s = 0.0;
};

struct JointState {
  Joints position, velocity, acceleration;  //!< the arm's dof() values each
};

//! The fastest synchronised trapezoid for from → to with these limits.
TimedMove time_move(const Joints& from, const Joints& to, const Joints& max_velocity, const Joints& max_acceleration,
                    double start_s);

//! A program timed from t = 0: each leg's waypoints one move apart, and after
//! leg k (for k < viewpoints.size()) a dwell of `dwell_s` at viewpoints[k].
std::vector<TimedMove> time_program(const std::vector<std::vector<Joints>>& legs,
                                    const std::vector<std::int32_t>& viewpoints, const Joints& max_velocity,
                                    const Joints& max_acceleration, double dwell_s);

//! The state at time t of a sequence of back-to-back moves (clamped to its span).
JointState sample(const std::vector<TimedMove>& moves, double t);

//! Times at which to publish trajectory points: every move's ends and
//! profile corners, and in between at most `max_gap_s` apart.
std::vector<double> sample_times(const std::vector<TimedMove>& moves, double max_gap_s);

}  // namespace coverpath
