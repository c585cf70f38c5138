#pragma once
//! \file kinematics.h
//! Universal Robots e-series arms: the published DH parameters, limits,
//! forward kinematics and the closed-form inverse kinematics (up to eight
//! solutions per flange pose).
//!
//! Frames: `base` is DH frame 0 of Universal Robots' published parameters
//! (z along the first joint axis, up; right-handed, REP-103 units). The flange
//! is DH frame 6 (ROS `tool0`: z out of the flange).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace coverpath {

using Joints = Eigen::Matrix<double, 6, 1>;  //!< q1..q6, rad

struct UrModel {
  std::string name;  //!< "ur3e", "ur5e", "ur10e"
  // Standard DH (alpha = pi/2, 0, 0, pi/2, -pi/2, 0; a1 = a4 = a5 = a6 = 0;
  // d2 = d3 = 0), metres.
  double d1 = 0, a2 = 0, a3 = 0, d4 = 0, d5 = 0, d6 = 0;
  Joints lower, upper;       //!< position limits (rad)
  Joints max_velocity;       //!< rad/s
  Joints max_acceleration;   //!< rad/s²
};

//! The model by name: "ur3e" (default), "ur5e" or "ur10e". Throws
//! OptionError naming the known models for anything else.
UrModel ur_model(std::string_view name);

//! DH transform of joint i (0-based) at angle q: Rz(q) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d dh_transform(const UrModel& model, int joint, double q);

//! Frames 0..6 in the base frame: frame 0 is the identity, frame 6 the flange.
std::array<Eigen::Isometry3d, 7> joint_frames(const UrModel& model, const Joints& q);

//! The flange pose in the base frame.
Eigen::Isometry3d forward_kinematics(const UrModel& model, const Joints& q);

//! Every joint vector whose flange pose is `flange`, each joint wrapped to
//! (-pi, pi]; up to eight (shoulder left/right x wrist up/down x elbow up/down),
//! none when the pose is out of reach. At a wrist singularity (q5 = 0 or pi,
//! joints 4 and 6 aligned) q6 is set to `q6_if_singular` and q4 absorbs the
//! rest. Solutions are not checked against joint limits. Deterministic order.
std::vector<Joints> inverse_kinematics(const UrModel& model, const Eigen::Isometry3d& flange,
                                       double q6_if_singular = 0.0);

//! Every q + 2·pi·k (per joint, any k) inside the model's position limits;
//! empty when some joint has no such value. A value on a limit counts as
//! inside, so a joint at a multiple of 2π has three (−2π, 0, 2π).
std::vector<Joints> limit_equivalents(const UrModel& model, const Joints& q);

//! Wraps an angle to (-pi, pi].
double wrap_angle(double a);

}  // namespace coverpath
