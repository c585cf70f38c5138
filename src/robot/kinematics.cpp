#include "coverpath/robot/kinematics.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/robot/serial_chain.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>

namespace coverpath {
namespace fs = std::filesystem;
namespace {

constexpr double kTwoPi = 2.0 * M_PI;
// Arguments of acos this far past +-1 are rounding noise and are clamped; any
// further out and the branch does not exist.
constexpr double kAcosSlack = 1e-12;
// |sin q5| below this: joints 4 and 6 are aligned and only q4 + q6 (or q4 - q6)
// is defined. Honouring the caller's q6 so close to the singularity costs at
// most about |sin q5|·pi of pose error, far below any tolerance that matters.
constexpr double kWristSingular = 1e-10;
// Solutions whose joints all agree this closely (mod 2 pi) are one solution.
constexpr double kSameSolution = 1e-9;

constexpr std::array<double, 6> kAlpha = {M_PI / 2, 0.0, 0.0, M_PI / 2, -M_PI / 2, 0.0};

Joints uniform(double value) { return Joints::Constant(6, value); }

// The same for every model: each joint may turn twice (+-2 pi) except the
// elbow, which gets one turn (+-pi).
void set_position_limits(ArmModel& m) {
  m.upper = uniform(kTwoPi);
  m.upper(2) = M_PI;
  m.lower = -m.upper;
}

double deg(double degrees) { return degrees * M_PI / 180.0; }

double dh_d(const ArmModel& m, int joint) {
  switch (joint) {
    case 0: return m.d1;
    case 3: return m.d4;
    case 4: return m.d5;
    case 5: return m.d6;
    default: return 0.0;
  }
}

double dh_a(const ArmModel& m, int joint) {
  if (joint == 1) return m.a2;
  if (joint == 2) return m.a3;
  return 0.0;
}

// acos with the clamp described at kAcosSlack; nullopt when out of range.
std::optional<double> safe_acos(double x) {
  if (!std::isfinite(x) || std::abs(x) > 1.0 + kAcosSlack) return std::nullopt;
  return std::acos(std::clamp(x, -1.0, 1.0));
}

bool same_solution(const Joints& a, const Joints& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (std::abs(wrap_angle(a(i) - b(i))) > kSameSolution) return false;
  }
  return true;
}

// q2, q3 and q4 from the planar shoulder-elbow-wrist chain, once q1, q5 and q6
// are known; appends up to two solutions (elbow up and down).
void solve_planar(const ArmModel& m, const Eigen::Isometry3d& flange, double q1, double q5, double q6,
                  std::vector<Joints>& out) {
  // Frame 4 in frame 1. Joints 2..4 are parallel to z1, so this pose is
  // Rz(q2 + q3 + q4) Rx(pi/2) with origin a2·(c2, s2) + a3·(c23, s23).
  const Eigen::Isometry3d t14 = dh_transform(m, 0, q1).inverse(Eigen::Isometry) * flange *
                                dh_transform(m, 5, q6).inverse(Eigen::Isometry) *
                                dh_transform(m, 4, q5).inverse(Eigen::Isometry);
  const double x = t14.translation().x();
  const double y = t14.translation().y();
  const std::optional<double> elbow = safe_acos((x * x + y * y - m.a2 * m.a2 - m.a3 * m.a3) / (2.0 * m.a2 * m.a3));
  if (!elbow) return;
  const double q234 = std::atan2(t14.linear()(1, 0), t14.linear()(0, 0));
  for (const double q3 : {*elbow, -*elbow}) {
    // (x, y) is (a2 + a3·c3, a3·s3) turned by q2.
    const double q2 = std::atan2(y, x) - std::atan2(m.a3 * std::sin(q3), m.a2 + m.a3 * std::cos(q3));
    Joints q(6);
    q << q1, q2, q3, q234 - q2 - q3, q5, q6;
    for (int i = 0; i < 6; ++i) q(i) = wrap_angle(q(i));
    if (!q.allFinite()) continue;
    const bool seen = std::any_of(out.begin(), out.end(), [&](const Joints& o) { return same_solution(o, q); });
    if (!seen) out.push_back(q);
  }
}

}  // namespace

ArmModel ur_model(std::string_view name) {
  ArmModel m;
  m.name = std::string(name);
  m.max_velocity.resize(6);
  if (name == "ur3e") {
    m.d1 = 0.15185, m.a2 = -0.24355, m.a3 = -0.2132, m.d4 = 0.13105, m.d5 = 0.08535, m.d6 = 0.0921;
    m.max_velocity << deg(180), deg(180), deg(180), deg(360), deg(360), deg(360);
  } else if (name == "ur5e") {
    m.d1 = 0.1625, m.a2 = -0.425, m.a3 = -0.3922, m.d4 = 0.1333, m.d5 = 0.0997, m.d6 = 0.0996;
    m.max_velocity = uniform(deg(180));
  } else if (name == "ur10e") {
    m.d1 = 0.1807, m.a2 = -0.6127, m.a3 = -0.57155, m.d4 = 0.17415, m.d5 = 0.11985, m.d6 = 0.11655;
    m.max_velocity << deg(120), deg(120), deg(180), deg(180), deg(180), deg(180);
  } else {
    throw OptionError("unknown robot model '" + std::string(name) + "'; known models are ur3e, ur5e and ur10e");
  }
  set_position_limits(m);
  // Universal Robots publish no hard joint acceleration limits; 4 rad/s² is
  // our documented default for every joint of every model, not a UR figure.
  m.max_acceleration = uniform(4.0);
  return m;
}

Eigen::Isometry3d dh_transform(const ArmModel& model, int joint, double q) {
  if (joint < 0 || joint > 5) {
    throw OptionError("joint index " + std::to_string(joint) + " is out of range; UR arms have joints 0..5");
  }
  const double ct = std::cos(q), st = std::sin(q);
  const double ca = std::cos(kAlpha[joint]), sa = std::sin(kAlpha[joint]);
  const double a = dh_a(model, joint);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  // Rz(q) Tz(d) Tx(a) Rx(alpha) multiplied out.
  t.linear() << ct, -st * ca, st * sa,  //
      st, ct * ca, -ct * sa,            //
      0.0, sa, ca;
  t.translation() << a * ct, a * st, dh_d(model, joint);
  return t;
}

std::vector<std::string> ArmModel::joint_names() const {
  if (chain != nullptr) {
    std::vector<std::string> names;
    for (const ChainJoint& j : chain->joints) names.push_back(j.name);
    return names;
  }
  return {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"};
}

ArmFrames joint_frames(const ArmModel& model, const Joints& q) {
  ArmFrames frames;
  frames[0] = Eigen::Isometry3d::Identity();
  const std::size_t n = static_cast<std::size_t>(model.dof());
  if (model.chain != nullptr) {
    // Joints 1..n−1's own frames, then the flange (which the last link's
    // shapes are placed in: urdf_link_capsules).
    const std::vector<Eigen::Isometry3d> chain = chain_frames(*model.chain, q);
    for (std::size_t i = 0; i + 1 < n; ++i) frames[i + 1] = chain[i];
    frames[n] = chain.back();
    return frames;
  }
  for (int i = 0; i < 6; ++i) frames[i + 1] = frames[i] * dh_transform(model, i, q(i));
  return frames;
}

Eigen::Isometry3d forward_kinematics(const ArmModel& model, const Joints& q) {
  if (model.chain != nullptr) return chain_fk(*model.chain, q);
  return joint_frames(model, q)[6];
}

IkOptions planner_ik_options() {
  IkOptions options;
  options.sqp_after_stalls = std::numeric_limits<int>::max();
  return options;
}

double arm_reach(const ArmModel& model) {
  if (model.chain == nullptr) return std::abs(model.a2) + std::abs(model.a3) + model.d6;
  // Past the first joint's origin: every link's length, and the flange's.
  double reach = model.chain->tip.translation().norm();
  for (std::size_t i = 1; i < model.chain->joints.size(); ++i) reach += model.chain->joints[i].origin.translation().norm();
  return reach;
}

std::vector<Joints> inverse_kinematics(const ArmModel& model, const Eigen::Isometry3d& flange,
                                       double q6_if_singular, std::span<const Joints> seeds, int wanted) {
  if (!std::isfinite(q6_if_singular)) throw OptionError("q6_if_singular must be a finite angle in radians");
  std::vector<Joints> out;
  if (!flange.matrix().allFinite()) return out;
  if (model.numeric()) {
    // Out of reach without a search: the last joint's origin is a point
    // fixed in the flange's frame (the joint turns about its own axis), and
    // no farther from the first fixed joint origin (joint 2's when it sits on
    // joint 1's axis, else joint 1's) than the link lengths between them.
    const std::vector<ChainJoint>& joints = model.chain->joints;
    const Eigen::Vector3d wrist = flange * model.chain->tip.inverse().translation();
    const Eigen::Vector3d o2 = joints[1].origin.translation();
    const bool on_axis = o2.cross(joints[0].axis).norm() < 1e-12;
    const Eigen::Vector3d anchor = on_axis ? (joints[0].origin * o2) : joints[0].origin.translation();
    double links = 0.0;
    for (std::size_t i = on_axis ? 2 : 1; i < joints.size(); ++i) links += joints[i].origin.translation().norm();
    if ((wrist - anchor).norm() > links + 1e-9) return out;
    // Branches as the closed form would list them: up to eight distinct
    // solutions, the seeds' neighbours first; the same every call.
    IkOptions options = planner_ik_options();
    options.max_solutions = std::clamp(wanted, 1, 8);
    options.max_starts = options.max_solutions == 1 ? 8 : 32;
    std::vector<JointVector> starts(seeds.begin(), seeds.end());
    if (model.ik_seeds != nullptr) {
      const int more = options.max_starts - static_cast<int>(starts.size());
      for (JointVector& q : model.ik_seeds->nearest(flange, more)) starts.push_back(std::move(q));
    }
    for (const JointVector& q : solve_ik(*model.chain, flange, starts, options).solutions) out.push_back(q);
    return out;
  }
  const Eigen::Matrix3d& r = flange.linear();
  // Wrist centre (frame 5's origin): d5 runs along z4, which is normal to z1,
  // so the centre lies at height d4 along z1 = (s1, -c1, 0):
  // px·s1 - py·c1 = d4, i.e. sin(q1 - atan2(py, px)) = d4 / |p_xy|.
  const Eigen::Vector3d p05 = flange.translation() - model.d6 * r.col(2);
  const double radius = std::hypot(p05.x(), p05.y());
  const std::optional<double> shoulder = safe_acos(model.d4 / radius);
  if (!shoulder) return out;
  const double heading = std::atan2(p05.y(), p05.x()) + M_PI / 2;
  for (const double q1 : {heading + *shoulder, heading - *shoulder}) {
    const Eigen::Vector3d z1(std::sin(q1), -std::cos(q1), 0.0);
    // In frame 4, z6 = (-s5, c5, 0) and y4 = z1, so z6·z1 = c5; likewise
    // x6·z1 = s5·c6 and y6·z1 = -s5·s6. Taking q5 by atan2 rather than acos
    // keeps it accurate near q5 = 0 and pi.
    const double c5 = r.col(2).dot(z1);
    const double x6_z1 = r.col(0).dot(z1), y6_z1 = r.col(1).dot(z1);
    const double s5_abs = std::hypot(x6_z1, y6_z1);
    for (const double sign : {1.0, -1.0}) {
      const double q5 = std::atan2(sign * s5_abs, c5);
      const double q6 = s5_abs < kWristSingular ? q6_if_singular : std::atan2(-sign * y6_z1, sign * x6_z1);
      solve_planar(model, flange, q1, q5, q6, out);
    }
  }
  return out;
}

std::vector<Joints> limit_equivalents(const ArmModel& model, const Joints& q) {
  constexpr double kSlack = 1e-12;  // a value on a limit counts as inside it
  const int n = model.dof();
  std::array<std::vector<double>, kMaxJoints> options;
  for (int j = 0; j < n; ++j) {
    const double lo = model.lower(j), hi = model.upper(j);
    if (!std::isfinite(lo) || !std::isfinite(hi)) {
      throw OptionError("the position limits of joint " + std::to_string(j + 1) + " of " + model.name +
                        " must be finite");
    }
    if (!std::isfinite(q(j))) return {};
    const double base = wrap_angle(q(j));
    const double k_lo = std::ceil((lo - kSlack - base) / kTwoPi);
    const double k_hi = std::floor((hi + kSlack - base) / kTwoPi);
    for (double k = k_lo; k <= k_hi; ++k) options[j].push_back(std::clamp(base + kTwoPi * k, lo, hi));
    if (options[j].empty()) return {};
  }
  // Cartesian product, joint 1 varying slowest, each joint's values ascending.
  std::vector<Joints> out(1, Joints::Zero(n));
  for (int j = 0; j < n; ++j) {
    std::vector<Joints> next;
    next.reserve(out.size() * options[j].size());
    for (const Joints& partial : out) {
      for (const double v : options[j]) {
        next.push_back(partial);
        next.back()(j) = v;
      }
    }
    out = std::move(next);
  }
  return out;
}

double wrap_angle(double a) {
  // remainder() lands in [-pi, pi]; -pi belongs to the other end.
  const double r = std::remainder(a, kTwoPi);
  return r <= -M_PI ? r + kTwoPi : r;
}

ArmModel arm_from_urdf(std::shared_ptr<const SerialChain> chain, const std::string& closed_form) {
  const fs::path& urdf = chain->source;
  const int n = chain->dof();
  if (n < 1 || n > kMaxJoints) {
    throw CellError(urdf.string() + ": the chain has " + std::to_string(n) +
                    " moving joints; the planner drives arms of 6 or 7");
  }
  if (!closed_form.empty() && n != 6) {
    throw CellError(urdf.string() + ": robot.ik: " + closed_form + " is a closed form of 6 joints, and this chain has " +
                    std::to_string(n) + "; use ik: numeric");
  }
  ArmModel arm;
  if (!closed_form.empty()) {
    try {
      arm = ur_model(closed_form);
    } catch (const OptionError& e) {
      throw CellError(urdf.string() + ": robot.ik: " + e.what());
    }
  }
  arm.name = chain->name;
  arm.lower.resize(n), arm.upper.resize(n), arm.max_velocity.resize(n), arm.max_acceleration.resize(n);
  for (int i = 0; i < n; ++i) {
    const ChainJoint& j = chain->joints[static_cast<std::size_t>(i)];
    arm.lower[i] = j.lower;
    arm.upper[i] = j.upper;
    arm.max_velocity[i] = j.max_velocity;
    arm.max_acceleration[i] = j.max_acceleration;
    if (j.prismatic) {
      throw CellError(urdf.string() + ": joint '" + j.name + "' is prismatic; the planner drives revolute arms");
    }
  }
  // The planner turns the nozzle about its jet with the last joint alone
  // (RobotOptions::free_roll), and the tool sits on the flange's z: the last
  // joint must turn about that axis.
  const ChainJoint& last = chain->joints.back();
  const Eigen::Vector3d axis_in_tip = chain->tip.linear().transpose() * last.axis;
  const Eigen::Vector3d tip_off_axis = chain->tip.translation() - chain->tip.translation().dot(last.axis) * last.axis;
  if (std::abs(std::abs(axis_in_tip.z()) - 1.0) > 1e-9 || tip_off_axis.norm() > 1e-9) {
    throw CellError(urdf.string() + ": joint '" + last.name + "' does not turn about the z axis of '" + chain->tip_link +
                    "', where the tool is mounted; name the flange link (tool0, whose z the last joint turns about) as "
                    "robot.tip_link");
  }
  arm.chain = std::move(chain);
  arm.closed_form = !closed_form.empty();
  if (!arm.closed_form) arm.ik_seeds = std::make_shared<const IkSeedLibrary>(*arm.chain);
  if (arm.closed_form) {
    // The closed form drives the arm only where it is the URDF's arm.
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int trial = 0; trial < 200; ++trial) {
      Joints q(6);
      for (int i = 0; i < 6; ++i) q[i] = arm.lower[i] + unit(rng) * (arm.upper[i] - arm.lower[i]);
      ArmModel dh = arm;
      dh.chain = nullptr;
      const Eigen::Isometry3d a = chain_fk(*arm.chain, q), b = forward_kinematics(dh, q);
      const double gap = std::max((a.translation() - b.translation()).norm(),
                                  Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle());
      if (gap > 1e-9) {
        throw CellError(urdf.string() + ": robot.ik: " + closed_form + " asks for the " + closed_form +
                        "'s closed form, but this URDF's flange lies " + std::to_string(gap) +
                        " (m or rad) from the " + closed_form + "'s at some joint angles: it is another arm, or "
                        "its tip_link is not the flange (tool0); use ik: numeric");
      }
    }
  }
  return arm;
}

}  // namespace coverpath
