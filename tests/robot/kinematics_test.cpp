#include "coverpath/robot/kinematics.h"

#include "coverpath/core/exceptions.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>

namespace coverpath {
namespace {

const std::array<std::string, 3> kModels = {"ur3e", "ur5e", "ur10e"};

double position_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

double rotation_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

bool same_angles(const Joints& a, const Joints& b, double tolerance) {
  for (int i = 0; i < 6; ++i) {
    if (std::abs(wrap_angle(a(i) - b(i))) > tolerance) return false;
  }
  return true;
}

Joints wrapped(Joints q) {
  for (int i = 0; i < 6; ++i) q(i) = wrap_angle(q(i));
  return q;
}

Joints random_joints(const ArmModel& m, std::mt19937_64& rng) {
  Joints q(6);
  for (int i = 0; i < 6; ++i) q(i) = std::uniform_real_distribution<double>(m.lower(i), m.upper(i))(rng);
  return q;
}

// Uniform over rotations: a normalised 4-D Gaussian is a uniform unit quaternion.
Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized().toRotationMatrix();
}

// The DH chain built from its four elementary motions, each written out on
// its own, so that it shares no code with dh_transform's multiplied-out form.
Eigen::Matrix4d rot_z(double t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 0) = std::cos(t), m(0, 1) = -std::sin(t), m(1, 0) = std::sin(t), m(1, 1) = std::cos(t);
  return m;
}

Eigen::Matrix4d rot_x(double t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(1, 1) = std::cos(t), m(1, 2) = -std::sin(t), m(2, 1) = std::sin(t), m(2, 2) = std::cos(t);
  return m;
}

Eigen::Matrix4d shift(double x, double z) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 3) = x, m(2, 3) = z;
  return m;
}

Eigen::Matrix4d reference_flange(const ArmModel& m, const Joints& q) {
  const double d[6] = {m.d1, 0, 0, m.d4, m.d5, m.d6};
  const double a[6] = {0, m.a2, m.a3, 0, 0, 0};
  const double alpha[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 6; ++i) t = t * rot_z(q(i)) * shift(0, d[i]) * shift(a[i], 0) * rot_x(alpha[i]);
  return t;
}

TEST(ArmModel, KnownModelsCarryThePublishedValues) {
  const ArmModel ur3e = ur_model("ur3e");
  EXPECT_EQ(ur3e.name, "ur3e");
  EXPECT_DOUBLE_EQ(ur3e.d1, 0.15185);
  EXPECT_DOUBLE_EQ(ur3e.a3, -0.2132);
  EXPECT_DOUBLE_EQ(ur3e.max_velocity(2), M_PI);
  EXPECT_DOUBLE_EQ(ur3e.max_velocity(3), 2 * M_PI);
  EXPECT_DOUBLE_EQ(ur_model("ur5e").a2, -0.425);
  EXPECT_DOUBLE_EQ(ur_model("ur5e").max_velocity(5), M_PI);
  const ArmModel ur10e = ur_model("ur10e");
  EXPECT_DOUBLE_EQ(ur10e.d6, 0.11655);
  EXPECT_DOUBLE_EQ(ur10e.max_velocity(1), 2 * M_PI / 3);
  EXPECT_DOUBLE_EQ(ur10e.max_velocity(2), M_PI);
  for (const std::string& name : kModels) {
    const ArmModel m = ur_model(name);
    for (int j = 0; j < 6; ++j) {
      const double limit = j == 2 ? M_PI : 2 * M_PI;
      EXPECT_DOUBLE_EQ(m.upper(j), limit) << name << " joint " << j + 1;
      EXPECT_DOUBLE_EQ(m.lower(j), -limit) << name << " joint " << j + 1;
      EXPECT_DOUBLE_EQ(m.max_acceleration(j), 4.0);
    }
  }
}

TEST(ArmModel, UnknownNameThrowsAnOptionErrorListingTheModels) {
  try {
    ur_model("ur4");
    FAIL() << "ur4 was accepted";
  } catch (const OptionError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidOption);
    for (const std::string& name : kModels) EXPECT_NE(message.find(name), std::string::npos) << message;
  }
  EXPECT_THROW(ur_model(""), OptionError);
  EXPECT_THROW(ur_model("UR5"), OptionError);
}

TEST(WrapAngle, LandsInTheHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_angle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(wrap_angle(-M_PI), M_PI);
  EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
  EXPECT_NEAR(wrap_angle(1.5 * M_PI), -0.5 * M_PI, 1e-15);
  EXPECT_NEAR(wrap_angle(-7.0), -7.0 + 2 * M_PI, 1e-15);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-100.0, 100.0);
  for (int i = 0; i < 10000; ++i) {
    const double a = angle(rng);
    const double w = wrap_angle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    const double turns = (a - w) / (2 * M_PI);
    EXPECT_NEAR(turns, std::round(turns), 1e-12);
  }
}

TEST(ForwardKinematics, MatchesAnIndependentDhProduct) {
  std::mt19937_64 rng(3);
  for (const std::string& name : kModels) {
    const ArmModel m = ur_model(name);
    for (int i = 0; i < 500; ++i) {
      const Joints q = i == 0 ? Joints::Zero(6) : random_joints(m, rng);
      const Eigen::Matrix4d expected = reference_flange(m, q);
      EXPECT_LT((forward_kinematics(m, q).matrix() - expected).cwiseAbs().maxCoeff(), 1e-14) << name;
      const auto frames = joint_frames(m, q);
      EXPECT_TRUE(frames[0].isApprox(Eigen::Isometry3d::Identity(), 0.0));
      EXPECT_EQ(frames[6].matrix(), forward_kinematics(m, q).matrix());
    }
  }
}

TEST(ForwardKinematics, Ur3eAtZeroMatchesTheHandDerivation) {
  // At q = 0, frame 1 is raised by d1 and turned so that z1 = -y0; a2 and a3
  // run along x0; d4 runs along z3 = -y0; frame 4 has z4 = -z0, so d5 lowers
  // the wrist; frame 5 has z5 = -y0 again, so d6 runs along -y0. Hence the
  // flange at (a2 + a3, -(d4 + d6), d1 - d5) with x6 = x0, y6 = z0, z6 = -y0.
  const Eigen::Isometry3d t = forward_kinematics(ur_model("ur3e"), Joints::Zero(6));
  EXPECT_NEAR(t.translation().x(), -0.45675, 1e-15);
  EXPECT_NEAR(t.translation().y(), -0.22315, 1e-15);
  EXPECT_NEAR(t.translation().z(), 0.0665, 1e-15);
  Eigen::Matrix3d r;
  r << 1, 0, 0,  //
      0, 0, -1,  //
      0, 1, 0;
  EXPECT_LT((t.linear() - r).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(DhTransform, RejectsAJointIndexOutOfRange) {
  EXPECT_THROW(dh_transform(ur_model("ur3e"), 6, 0.0), OptionError);
  EXPECT_THROW(dh_transform(ur_model("ur3e"), -1, 0.0), OptionError);
}

// The shoulder, elbow and wrist singularities of a UR arm: wrist centre at
// distance d4 from the base axis, arm stretched or folded, joints 4 and 6
// aligned. Near them the branches merge and the input is not recoverable.
bool near_singular(const ArmModel& m, const Joints& q) {
  if (std::abs(std::sin(q(4))) < 1e-3 || std::abs(std::sin(q(2))) < 1e-3) return true;
  const Eigen::Isometry3d flange = forward_kinematics(m, q);
  const Eigen::Vector3d wrist = flange.translation() - m.d6 * flange.linear().col(2);
  // Within 1 mm of it, i.e. the centre's offset along x1 below 1 mm.
  return wrist.head<2>().squaredNorm() - m.d4 * m.d4 < 1e-6;
}

TEST(InverseKinematics, EverySolutionReachesThePoseAndTheInputIsAmongThem) {
  std::mt19937_64 rng(20240611);
  double max_position = 0, max_rotation = 0;
  for (const std::string& name : kModels) {
    const ArmModel m = ur_model(name);
    int checked = 0, recovered = 0, recoverable = 0;
    for (int i = 0; i < 3000; ++i) {
      const Joints q = random_joints(m, rng);
      const Eigen::Isometry3d target = forward_kinematics(m, q);
      const std::vector<Joints> solutions = inverse_kinematics(m, target);
      ASSERT_GE(solutions.size(), 1u) << name << " q = " << q.transpose();
      ASSERT_LE(solutions.size(), 8u);
      for (std::size_t s = 0; s < solutions.size(); ++s) {
        const Joints& sol = solutions[s];
        ASSERT_TRUE(sol.allFinite());
        EXPECT_EQ(sol, wrapped(sol));
        EXPECT_GT(sol.minCoeff(), -M_PI);
        const Eigen::Isometry3d reached = forward_kinematics(m, sol);
        const double dp = position_error(reached, target), dr = rotation_error(reached, target);
        max_position = std::max(max_position, dp);
        max_rotation = std::max(max_rotation, dr);
        EXPECT_LE(dp, 1e-9) << name << " q = " << q.transpose() << " solution " << sol.transpose();
        EXPECT_LE(dr, 1e-9) << name << " q = " << q.transpose() << " solution " << sol.transpose();
        for (std::size_t o = 0; o < s; ++o) EXPECT_FALSE(same_angles(sol, solutions[o], 1e-9));
        ++checked;
      }
      if (near_singular(m, q)) continue;
      ++recoverable;
      const bool found = std::any_of(solutions.begin(), solutions.end(),
                                     [&](const Joints& s) { return same_angles(s, q, 1e-7); });
      recovered += found;
      EXPECT_TRUE(found) << name << " q = " << q.transpose();
    }
    EXPECT_GT(checked, 4 * 3000) << name;
    EXPECT_GT(recoverable, 2950) << name;
    std::cout << name << ": " << checked << " solutions checked, " << recovered << " of " << recoverable
              << " inputs recovered\n";
  }
  std::cout << "max position error " << max_position << " m, max rotation error " << max_rotation << " rad\n";
}

TEST(InverseKinematics, IsDeterministicAndFindsEightBranchesForAGenericPose) {
  const ArmModel m = ur_model("ur5e");
  Joints q(6);
  q << 0.3, -1.2, 1.0, -0.5, 0.8, 0.2;
  const std::vector<Joints> a = inverse_kinematics(m, forward_kinematics(m, q));
  const std::vector<Joints> b = inverse_kinematics(m, forward_kinematics(m, q));
  ASSERT_EQ(a.size(), 8u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]);
}

TEST(InverseKinematics, StaysAccurateAtAndNearSingularities) {
  double max_position = 0, max_rotation = 0;
  int checked = 0;
  for (const std::string& name : kModels) {
    const ArmModel m = ur_model(name);
    // Shoulder: with q2 = -pi/2 the wrist centre's offset along x1 is
    // a3·sin(q3) + d5·sin(q2 + q3 + q4); cancelling it puts the centre on the
    // cylinder of radius d4 around the base axis.
    const double q234 = std::asin(-m.a3 * std::sin(0.1) / m.d5);
    std::vector<Joints> poses;
    for (const double eps : {0.0, 1e-12, 9e-11, 1e-9, 1e-6, 1e-4}) {
      Joints q(6);
      q << 0.4, -M_PI / 2, 0.1, q234 + M_PI / 2 - 0.1 + eps, 0.7, -0.3;
      poses.push_back(q);
      q << 0.4, -0.9, 1.1, 0.6, eps, -2.6;  // wrist, q5 -> 0, q6 far from 0.5
      poses.push_back(q);
      q << 0.4, -0.9, 1.1, 0.6, M_PI - eps, -0.3;  // wrist, q5 -> pi
      poses.push_back(q);
      q << 0.4, -0.9, eps, 0.6, 1.3, -0.3;  // elbow stretched
      poses.push_back(q);
      q << 0.4, -0.9, M_PI - eps, 0.6, 1.3, -0.3;  // elbow folded
      poses.push_back(q);
    }
    for (const Joints& q : poses) {
      const Eigen::Isometry3d target = forward_kinematics(m, q);
      const std::vector<Joints> solutions = inverse_kinematics(m, target, 0.5);
      EXPECT_GE(solutions.size(), 1u) << name << " q = " << q.transpose();
      for (const Joints& s : solutions) {
        ASSERT_TRUE(s.allFinite());
        const Eigen::Isometry3d reached = forward_kinematics(m, s);
        max_position = std::max(max_position, position_error(reached, target));
        max_rotation = std::max(max_rotation, rotation_error(reached, target));
        EXPECT_LE(position_error(reached, target), 1e-9) << name << " q = " << q.transpose();
        EXPECT_LE(rotation_error(reached, target), 1e-9) << name << " q = " << q.transpose();
        ++checked;
      }
    }
  }
  std::cout << checked << " solutions checked near singularities; max position error " << max_position
            << " m, max rotation error " << max_rotation << " rad\n";
}

TEST(InverseKinematics, UnreachablePosesHaveNoSolution) {
  const ArmModel m = ur_model("ur3e");  // reach about 0.5 m
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 200; ++i) {
    Eigen::Isometry3d flange = Eigen::Isometry3d::Identity();
    flange.linear() = random_rotation(rng);
    flange.translation() = 2.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    EXPECT_TRUE(inverse_kinematics(m, flange).empty()) << flange.matrix();
  }
  // A wrist centre on the base axis lies nearer than d4 to it.
  Eigen::Isometry3d on_axis = Eigen::Isometry3d::Identity();
  on_axis.translation() = Eigen::Vector3d(0, 0, 0.3 + m.d6);
  EXPECT_TRUE(inverse_kinematics(m, on_axis).empty());
  Eigen::Isometry3d broken = Eigen::Isometry3d::Identity();
  broken.translation().x() = std::nan("");
  EXPECT_TRUE(inverse_kinematics(m, broken).empty());
  EXPECT_THROW(inverse_kinematics(m, Eigen::Isometry3d::Identity(), INFINITY), OptionError);
}

TEST(InverseKinematics, RandomPosesGiveEitherNothingOrExactFiniteSolutions) {
  std::mt19937_64 rng(9);
  for (const std::string& name : kModels) {
    const ArmModel m = ur_model(name);
    // A cube a little wider than the reach, so that both outcomes are common.
    const double reach = -m.a2 - m.a3 + m.d4 + m.d5 + m.d6;
    std::uniform_real_distribution<double> coordinate(-1.2 * reach, 1.2 * reach);
    int reachable = 0, unreachable = 0;
    for (int i = 0; i < 3000; ++i) {
      Eigen::Isometry3d flange = Eigen::Isometry3d::Identity();
      flange.linear() = random_rotation(rng);
      flange.translation() << coordinate(rng), coordinate(rng), coordinate(rng);
      const std::vector<Joints> solutions = inverse_kinematics(m, flange);
      (solutions.empty() ? unreachable : reachable) += 1;
      for (const Joints& s : solutions) {
        ASSERT_TRUE(s.allFinite());
        const Eigen::Isometry3d reached = forward_kinematics(m, s);
        EXPECT_LE(position_error(reached, flange), 1e-9);
        EXPECT_LE(rotation_error(reached, flange), 1e-9);
      }
    }
    EXPECT_GT(reachable, 100) << name;
    EXPECT_GT(unreachable, 100) << name;
  }
}

TEST(InverseKinematics, AtAWristSingularityQ6TakesTheGivenValue) {
  for (const std::string& name : kModels) {
    const ArmModel m = ur_model(name);
    Joints q(6);
    q << 0.3, -1.0, 1.2, 0.4, 0.0, 0.7;
    const Eigen::Isometry3d target = forward_kinematics(m, q);
    for (const double q6 : {0.25, 4.0, -M_PI}) {
      int singular = 0;
      for (const Joints& s : inverse_kinematics(m, target, q6)) {
        const Eigen::Isometry3d reached = forward_kinematics(m, s);
        EXPECT_LE(position_error(reached, target), 1e-9);
        EXPECT_LE(rotation_error(reached, target), 1e-9);
        if (std::abs(std::sin(s(4))) > 1e-9) continue;
        ++singular;
        EXPECT_NEAR(s(5), wrap_angle(q6), 1e-12) << name;
        // With z4 and z6 aligned only q4 + q6 matters; the input's elbow
        // branch keeps the input's sum.
        if (std::abs(s(2) - q(2)) < 1e-9) {
          EXPECT_NEAR(wrap_angle(s(3) + s(5) - q(3) - q(5)), 0.0, 1e-9);
        }
      }
      EXPECT_EQ(singular, 2) << name << ": one per elbow branch";
    }
  }
}

TEST(LimitEquivalents, EachJointButTheElbowHasTwoTurns) {
  for (const std::string& name : kModels) {
    const ArmModel m = ur_model(name);
    const Joints q = Joints::Constant(6, 0.5);
    const std::vector<Joints> all = limit_equivalents(m, q);
    ASSERT_EQ(all.size(), 32u) << name;
    const Eigen::Isometry3d pose = forward_kinematics(m, q);
    for (std::size_t i = 0; i < all.size(); ++i) {
      const Joints& e = all[i];
      EXPECT_TRUE((e.array() >= m.lower.array()).all() && (e.array() <= m.upper.array()).all());
      EXPECT_TRUE(same_angles(e, q, 1e-12));
      EXPECT_DOUBLE_EQ(e(2), 0.5);
      EXPECT_LE(position_error(forward_kinematics(m, e), pose), 1e-12);
      EXPECT_LE(rotation_error(forward_kinematics(m, e), pose), 1e-12);
      for (std::size_t o = 0; o < i; ++o) EXPECT_GT((e - all[o]).cwiseAbs().maxCoeff(), 1.0);
    }
  }
}

TEST(LimitEquivalents, ValuesOnALimitCount) {
  // 0 and the limits +-2 pi are all inside [-2 pi, 2 pi]: three per joint.
  const ArmModel m = ur_model("ur3e");
  const std::vector<Joints> all = limit_equivalents(m, Joints::Zero(6));
  EXPECT_EQ(all.size(), 243u);
  for (const Joints& e : all) {
    EXPECT_TRUE((e.array() >= m.lower.array()).all() && (e.array() <= m.upper.array()).all());
  }
  // The elbow at exactly pi sits on its limit, and so does -pi: two values.
  Joints q = Joints::Constant(6, 0.5);
  q(2) = M_PI;
  EXPECT_EQ(limit_equivalents(m, q).size(), 64u);
}

TEST(LimitEquivalents, ATooNarrowRangeLeavesNone) {
  ArmModel m = ur_model("ur5e");
  m.lower(0) = m.upper(0) = 0.0;
  Joints q = Joints::Constant(6, 0.5);
  q(0) = 1.0;
  EXPECT_TRUE(limit_equivalents(m, q).empty());
  q(0) = 2 * M_PI;  // one turn from 0, within rounding
  const std::vector<Joints> pinned = limit_equivalents(m, q);
  ASSERT_EQ(pinned.size(), 16u);
  for (const Joints& e : pinned) EXPECT_EQ(e(0), 0.0);
  q(0) = std::nan("");
  EXPECT_TRUE(limit_equivalents(m, q).empty());
}

}  // namespace
}  // namespace coverpath
