#pragma once
//! \file kinematics.h
//! The arm the planner drives: a Universal Robots e-series model (the
//! published DH parameters, limits, forward kinematics and the closed-form
//! inverse kinematics, up to eight solutions per flange pose), or any 6- or
//! 7-joint serial arm from its URDF (serial_chain.h: numeric inverse
//! kinematics).
//!
//! Frames: `base` is DH frame 0 of Universal Robots' published parameters
//! (z along the first joint axis, up; right-handed, REP-103 units), or a
//! URDF's base_link. The flange is DH frame 6 (ROS `tool0`: z out of the
//! flange), or the URDF's tip_link: frame dof() of joint_frames().

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace coverpath {

//! The most joints an arm may have: 7 (a redundant arm such as the Panda).
constexpr int kMaxJoints = 7;
//! q1..qn, rad: one value per joint of the arm (ArmModel::dof()). The size is
//! the arm's; the storage is fixed (kMaxJoints), so no vector allocates.
using Joints = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxJoints, 1>;
//! Frames 0..dof() of joint_frames(): the base, then one per joint; the flange last.
using ArmFrames = std::array<Eigen::Isometry3d, kMaxJoints + 1>;

struct SerialChain;
class IkSeedLibrary;

struct ArmModel {
  std::string name;  //!< "ur3e", "ur5e", "ur10e", or the URDF's robot name
  //! Every Joints below (and every configuration of this arm) has dof()
  //! entries: 6 for a UR, the chain's for a URDF arm.
  // Standard DH (alpha = pi/2, 0, 0, pi/2, -pi/2, 0; a1 = a4 = a5 = a6 = 0;
  // d2 = d3 = 0), metres. Zero for a URDF arm without the closed form.
  double d1 = 0, a2 = 0, a3 = 0, d4 = 0, d5 = 0, d6 = 0;
  Joints lower, upper;       //!< position limits (rad)
  Joints max_velocity;       //!< rad/s
  Joints max_acceleration;   //!< rad/s²
  //! A URDF arm's chain: its frames place the collision shapes, and its
  //! numeric inverse kinematics solves unless `closed_form`: a UR read from
  //! its URDF may keep the closed form, the DH fields then being the UR
  //! model's (arm_from_urdf checks that the two agree).
  std::shared_ptr<const SerialChain> chain;
  //! A numeric arm's warm starts: its inverse kinematics starts from the
  //! seeds it is given, then from the entries nearest the pose.
  std::shared_ptr<const IkSeedLibrary> ik_seeds;
  bool closed_form = true;
  bool numeric() const { return chain != nullptr && !closed_form; }
  int dof() const { return static_cast<int>(lower.size()); }
  //! The last joint, which turns the flange about its z (the nozzle's roll).
  int roll_joint() const { return dof() - 1; }
  //! The joints' names: the URDF's, or the UR ROS driver's.
  std::vector<std::string> joint_names() const;
};

//! The model by name: "ur3e" (default), "ur5e" or "ur10e". Throws
//! OptionError naming the known models for anything else.
ArmModel ur_model(std::string_view name);

//! DH transform of joint i (0-based) at angle q: Rz(q) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d dh_transform(const ArmModel& model, int joint, double q);

//! Frames 0..n (n = dof()) in the base frame: frame 0 is the identity,
//! frame n the flange; entries past n are unset. A UR's are its DH frames; a
//! URDF arm's frame k (1..n−1) is its k-th joint's frame at q (the k-th
//! moving link's own), with or without the closed form.
ArmFrames joint_frames(const ArmModel& model, const Joints& q);

//! The flange pose in the base frame.
Eigen::Isometry3d forward_kinematics(const ArmModel& model, const Joints& q);

//! Every joint vector whose flange pose is `flange`, each joint wrapped to
//! (-pi, pi]; up to eight (shoulder left/right x wrist up/down x elbow up/down),
//! none when the pose is out of reach. At a wrist singularity (q5 = 0 or pi,
//! joints 4 and 6 aligned) q6 is set to `q6_if_singular` and q4 absorbs the
//! rest. Solutions are not checked against joint limits. Deterministic order.
//! A numeric arm returns up to `wanted` (at most eight) distinct solutions
//! within its limits, those nearest `seeds` first (then from its seed
//! library's entries nearest the pose): a 6-joint arm's branches,
//! or points spread along a 7-joint arm's self-motion; the closed form
//! returns every branch whatever `wanted` says.
std::vector<Joints> inverse_kinematics(const ArmModel& model, const Eigen::Isometry3d& flange,
                                       double q6_if_singular = 0.0, std::span<const Joints> seeds = {},
                                       int wanted = 8);

struct IkOptions;
//! The numeric IK settings inverse_kinematics() uses for a URDF arm: damped
//! least squares from the seeds and random starts, without the SQP rescue
//! (serial_chain.h), which costs most of a failing call (an unreachable
//! pose) and, over the planner's few starts, finds next to nothing that
//! another start does not (bench_ik prints both).
IkOptions planner_ik_options();

//! The farthest the flange gets from the first joint's axis origin, at most
//! (the sum of the links' lengths).
double arm_reach(const ArmModel& model);

//! The arm of a URDF chain of 6 or 7 revolute joints: its limits and
//! speeds, and the closed form when `closed_form` names a UR model
//! ("ur3e"...), which must then agree with the chain's own forward
//! kinematics (CellError naming the worst pose otherwise). Throws CellError
//! for a prismatic joint, for a closed form asked of other than 6 joints,
//! and for a last joint that does not turn the flange about its z.
ArmModel arm_from_urdf(std::shared_ptr<const SerialChain> chain, const std::string& closed_form = "");

//! Every q + 2·pi·k (per joint, any k) inside the model's position limits;
//! empty when some joint has no such value. A value on a limit counts as
//! inside, so a joint at a multiple of 2π has three (−2π, 0, 2π).
std::vector<Joints> limit_equivalents(const ArmModel& model, const Joints& q);

//! Wraps an angle to (-pi, pi].
double wrap_angle(double a);

}  // namespace coverpath
