#pragma once
//! \file time_optimal.h
//! Time-optimal motion along a joint-space path (issue 15). The path runs
//! through waypoints on straight segments, with each corner replaced by a
//! circular arc that stays within a given deviation of it (Kunz & Stilman,
//! "Time-optimal trajectory generation for path following with bounded
//! acceleration and velocity", RSS 2012); with no deviation allowed the path
//! keeps its corners and the motion stops at each. The timing is the
//! fastest from rest to rest under every joint's speed and acceleration
//! limit: a reachability analysis on a grid along the path (TOPP-RA's
//! scheme: the largest reachable speed² backwards from the end, then the
//! greatest acceleration forwards from the start that stays inside it), each
//! grid interval one constant path acceleration whose limits hold at both
//! of its ends.

#include "coverpath/robot/kinematics.h"
#include "coverpath/robot/trajectory.h"

#include <vector>

namespace coverpath {

//! A C¹ path: straight pieces and circular blends, by arc length s ∈ [0, length()].
class BlendedPath {
 public:
  //! `max_deviation_rad`: how far (Euclidean, joint space) a blend may pass
  //! from its corner; 0 keeps every corner sharp. A blend also uses at most
  //! half of each segment beside it. Repeated waypoints count once.
  BlendedPath(const std::vector<Joints>& waypoints, double max_deviation_rad);
  //! Per waypoint: its own largest deviation (0: sharp), and whether the
  //! path must pass through it (`through`, may be empty: none). A through
  //! corner's blend passes exactly through the waypoint at the arc's middle:
  //! the straight pieces beside it move out by at most its deviation, to
  //! virtual corners found by a fixed-point iteration; where that does not
  //! settle to 1e-12 rad the corner stays sharp.
  BlendedPath(const std::vector<Joints>& waypoints, const std::vector<double>& deviation_rad,
              const std::vector<char>& through);

  //! A stretch of the path and the waypoints (indices into those given)
  //! whose blends shape it: made sharp, the stretch is the straight segment
  //! between the given waypoints again.
  struct Span {
    double start = 0.0, end = 0.0;
    std::size_t first = 0, last = 0;
    bool arc = false;
  };
  std::vector<Span> spans() const;
  //! Where the path is closest to (for a through or sharp corner: at) given waypoint i.
  double waypoint_s(std::size_t i) const { return waypoint_s_[i]; }
  //! How many corners are blended (a through corner counts once).
  std::size_t blends() const { return blends_; }

  double length() const { return length_; }
  Joints position(double s) const;
  //! dq/ds and d²q/ds² at s, of the piece that starts at or before s (at
  //! a piece's end, `left` takes the piece that ends there).
  Joints tangent(double s, bool left = false) const;
  Joints curvature(double s, bool left = false) const;
  //! Where the pieces meet (0 and length() included), in order; at a sharp
  //! corner the tangent jumps and the motion must stop.
  const std::vector<double>& breaks() const { return breaks_; }
  const std::vector<double>& sharp_corners() const { return sharp_; }

 private:
  struct Piece {
    double start = 0.0, length = 0.0;
    bool arc = false;
    Joints p, u;     // straight: from p along the unit u
    Joints c, x, y;  // arc: c + r (x cos θ + y sin θ), θ = (s − start) / r
    double r = 0.0;
    std::size_t first = 0, last = 0;  // the given waypoints that shape it
  };
  std::size_t piece_at(double s, bool left) const;
  std::vector<Piece> pieces_;
  std::vector<double> breaks_, sharp_, waypoint_s_;
  double length_ = 0.0;
  Eigen::Index dof_ = 0;  // the waypoints' size
  std::size_t blends_ = 0;
};

//! The fastest rest-to-rest timing of a path, sampled at any time.
class TimedPath {
 public:
  //! `margin` (< 1) scales the limits for the grid, so that what happens
  //! between grid points stays inside the true limits. `step_rad`: the
  //! grid's spacing along the path (finer on blends).
  TimedPath(BlendedPath path, const Joints& max_velocity, const Joints& max_acceleration, double step_rad = 1e-3,
            double margin = 0.999);

  double duration() const { return times_.empty() ? 0.0 : times_.back(); }
  const BlendedPath& path() const { return path_; }
  JointState sample(double t) const;
  //! The grid's times.
  const std::vector<double>& times() const { return times_; }
  //! When the motion is at s (exact at grid points: every break of the path).
  double time_at(double s) const;
  //! A publishing schedule: times between which one constant acceleration
  //! per joint (the velocity change over the time) stays within 1e-6 rad of
  //! the motion and within 5 % of each joint's limit of its acceleration.
  //! A straight piece needs only its profile's corners.
  const std::vector<double>& knots() const { return knots_; }

 private:
  void find_knots(const Joints& max_acceleration);
  BlendedPath path_;
  std::vector<double> s_, x_, u_, times_;  // per grid point: s, ṡ²; per interval: s̈; time at each point
  std::vector<double> knots_;
};

}  // namespace coverpath
