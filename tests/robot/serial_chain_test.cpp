// Arms from their URDF: the example files' forward kinematics against KDL's
// own DH frames built from the published tables (an independent product),
// the URDF UR3e against coverpath's closed form, the Jacobian against finite
// differences, FK(IK(T)) = T over thousands of poses per arm, and a clear
// error for each kind of URDF the planner cannot take.

#include "coverpath/core/exceptions.h"
#include "coverpath/pipeline.h"
#include "coverpath/robot/cell.h"
#include "coverpath/robot/collision.h"
#include "coverpath/robot/kinematics.h"
#include "coverpath/robot/robot_io.h"
#include "coverpath/robot/serial_chain.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <random>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

fs::path robots_dir() { return fs::path(COVERPATH_SOURCE_DIR) / "examples" / "robots"; }

struct DhRow {
  double offset, d, a, alpha;
};

// The tables dh_to_urdf.py wrote the files from, typed again here.
const std::vector<DhRow> kUr3e = {{0, 0.15185, 0, M_PI / 2}, {0, 0, -0.24355, 0}, {0, 0, -0.2132, 0},
                                  {0, 0.13105, 0, M_PI / 2}, {0, 0.08535, 0, -M_PI / 2}, {0, 0.0921, 0, 0}};
const std::vector<DhRow> kIrb120 = {{0, 0.290, 0, -M_PI / 2}, {-M_PI / 2, 0, 0.270, 0}, {0, 0, 0.070, -M_PI / 2},
                                    {0, 0.302, 0, M_PI / 2},  {0, 0, 0, -M_PI / 2},      {M_PI, 0.072, 0, 0}};
// Modified DH rows (a_{i-1}, alpha_{i-1} with d_i), then the flange.
const std::vector<DhRow> kPanda = {{0, 0.333, 0, 0},         {0, 0, 0, -M_PI / 2},       {0, 0.316, 0, M_PI / 2},
                                   {0, 0, 0.0825, M_PI / 2}, {0, 0.384, -0.0825, -M_PI / 2}, {0, 0, 0, M_PI / 2},
                                   {0, 0, 0.088, M_PI / 2},  {0, 0.107, 0, 0}};

// KDL's chain for a DH table: standard (KDL::Frame::DH) or modified
// (KDL::Frame::DH_Craig1989). A joint's offset turns about its axis before
// the segment's frame (KDL 1.5's Joint leaves its own offset out of pose()).
KDL::Chain kdl_chain(const std::vector<DhRow>& rows, bool modified) {
  KDL::Chain chain;
  if (!modified) {
    for (const DhRow& r : rows) {
      chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                    KDL::Frame(KDL::Rotation::RotZ(r.offset)) * KDL::Frame::DH(r.a, r.alpha, r.d, 0.0)));
    }
    return chain;
  }
  // Craig: joint i sits after Rx(alpha_{i-1}) Tx(a_{i-1}), then Tz(d_i).
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None), KDL::Frame::DH_Craig1989(rows[0].a, rows[0].alpha, rows[0].d, 0)));
  for (std::size_t i = 1; i < rows.size(); ++i) {
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ),
                                  KDL::Frame(KDL::Rotation::RotZ(rows[i - 1].offset)) *
                                      KDL::Frame::DH_Craig1989(rows[i].a, rows[i].alpha, rows[i].d, 0.0)));
  }
  return chain;
}

Eigen::Isometry3d kdl_fk(const KDL::Chain& chain, const JointVector& q) {
  KDL::ChainFkSolverPos_recursive solver(chain);
  KDL::JntArray joints(chain.getNrOfJoints());
  for (unsigned i = 0; i < chain.getNrOfJoints(); ++i) joints(i) = q[i];
  KDL::Frame f;
  EXPECT_GE(solver.JntToCart(joints, f), 0);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
    t.translation()[r] = f.p[r];
  }
  return t;
}

JointVector random_joints(const SerialChain& chain, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  JointVector q(chain.dof());
  for (int i = 0; i < chain.dof(); ++i) {
    const ChainJoint& j = chain.joints[static_cast<std::size_t>(i)];
    q[i] = j.lower + unit(rng) * (j.upper - j.lower);
  }
  return q;
}

double pose_distance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return std::max((a.translation() - b.translation()).norm(), Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle());
}

struct Arm {
  const char* file;
  const std::vector<DhRow>* table;
  bool modified;
  int dof;
};
const Arm kArms[] = {{"ur3e.urdf", &kUr3e, false, 6}, {"abb_irb120.urdf", &kIrb120, false, 6},
                     {"franka_panda.urdf", &kPanda, true, 7}};

TEST(SerialChain, ExampleArmsMatchKdlsDhProduct) {
  for (const Arm& arm : kArms) {
    const SerialChain chain = read_urdf_chain(robots_dir() / arm.file);
    ASSERT_EQ(chain.dof(), arm.dof) << arm.file;
    EXPECT_EQ(chain.base_link, "base_link");
    EXPECT_EQ(chain.tip_link, "flange");
    const KDL::Chain kdl = kdl_chain(*arm.table, arm.modified);
    ASSERT_EQ(static_cast<int>(kdl.getNrOfJoints()), arm.dof);
    std::mt19937_64 rng(7);
    double worst = 0.0;
    for (int trial = 0; trial < 1000; ++trial) {
      const JointVector q = random_joints(chain, rng);
      worst = std::max(worst, pose_distance(chain_fk(chain, q), kdl_fk(kdl, q)));
    }
    EXPECT_LT(worst, 1e-12) << arm.file;
    // Every link has its sphere and (but for a zero-length link) its cylinder.
    EXPECT_GE(static_cast<int>(chain.shapes.size()), arm.dof + 1) << arm.file;
  }
}

TEST(SerialChain, UrdfUr3eAgreesWithTheClosedForm) {
  const SerialChain chain = read_urdf_chain(robots_dir() / "ur3e.urdf");
  const ArmModel ur = ur_model("ur3e");
  std::mt19937_64 rng(11);
  IkOptions options;
  options.max_solutions = 8;
  options.max_starts = 200;
  int matched = 0, closed_total = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q = random_joints(chain, rng);
    const Joints q6 = q;
    const Eigen::Isometry3d target = forward_kinematics(ur, q6);
    EXPECT_LT(pose_distance(chain_fk(chain, q), target), 1e-12);
    // Each numeric solution is one of the closed form's, up to turns of 2π.
    const std::vector<Joints> closed = inverse_kinematics(ur, target);
    closed_total += static_cast<int>(closed.size());
    const IkResult numeric = solve_ik(chain, target, {}, options);
    ASSERT_FALSE(numeric.solutions.empty()) << trial;
    for (const JointVector& s : numeric.solutions) {
      EXPECT_LT(pose_distance(chain_fk(chain, s), target), 1e-9);
      bool found = false;
      for (const Joints& c : closed) {
        Joints d = s - c;
        for (int i = 0; i < 6; ++i) d[i] = wrap_angle(d[i]);
        found = found || d.cwiseAbs().maxCoeff() < 1e-6;
      }
      EXPECT_TRUE(found) << "trial " << trial << ": a numeric solution the closed form does not have";
      matched += found;
    }
  }
  // The restarts find most of the closed form's branches.
  EXPECT_GT(matched, closed_total / 2);
}

TEST(SerialChain, JacobianMatchesFiniteDifferences) {
  for (const Arm& arm : kArms) {
    const SerialChain chain = read_urdf_chain(robots_dir() / arm.file);
    std::mt19937_64 rng(3);
    const JointVector q = random_joints(chain, rng);
    const auto jacobian = chain_jacobian(chain, q);
    const Eigen::Isometry3d t0 = chain_fk(chain, q);
    const double h = 1e-7;
    for (int i = 0; i < chain.dof(); ++i) {
      JointVector dq = q;
      dq[i] += h;
      const Eigen::Isometry3d t1 = chain_fk(chain, dq);
      const Eigen::Vector3d v = (t1.translation() - t0.translation()) / h;
      const Eigen::AngleAxisd w(t1.linear() * t0.linear().transpose());
      EXPECT_LT((v - jacobian.col(i).head<3>()).norm(), 1e-6) << arm.file << " joint " << i;
      EXPECT_LT((w.angle() * w.axis() / h - jacobian.col(i).tail<3>()).norm(), 1e-6) << arm.file << " joint " << i;
    }
  }
}

TEST(SerialChain, InverseKinematicsReachesThousandsOfPosesWithinLimits) {
  for (const Arm& arm : kArms) {
    const SerialChain chain = read_urdf_chain(robots_dir() / arm.file);
    std::mt19937_64 rng(2026);
    const int trials = 2000;
    int solved = 0;
    double worst = 0.0;
    for (int trial = 0; trial < trials; ++trial) {
      const Eigen::Isometry3d target = chain_fk(chain, random_joints(chain, rng));
      const IkResult r = solve_ik(chain, target);
      if (r.solutions.empty()) continue;
      ++solved;
      const JointVector& s = r.solutions.front();
      worst = std::max(worst, pose_distance(chain_fk(chain, s), target));
      EXPECT_TRUE(((s - chain.lower()).array() >= 0.0).all() && ((chain.upper() - s).array() >= 0.0).all());
    }
    EXPECT_GE(solved, trials * 995 / 1000) << arm.file;
    EXPECT_LT(worst, 1e-9) << arm.file;
  }
}

TEST(SerialChain, SeedsComeFirstAndSolutionsAreDistinct) {
  const SerialChain chain = read_urdf_chain(robots_dir() / "franka_panda.urdf");
  std::mt19937_64 rng(5);
  const JointVector q = random_joints(chain, rng);
  const Eigen::Isometry3d target = chain_fk(chain, q);
  JointVector near = q;
  near.array() += 0.02;
  IkOptions options;
  options.max_solutions = 4;
  const std::vector<JointVector> seeds = {near};
  const IkResult r = solve_ik(chain, target, seeds, options);
  ASSERT_EQ(r.solutions.size(), 4u);
  // From a seed 0.02 rad away, the first solution is the nearby one.
  EXPECT_LT((r.solutions.front() - q).cwiseAbs().maxCoeff(), 0.05);
  for (std::size_t a = 0; a < r.solutions.size(); ++a) {
    for (std::size_t b = a + 1; b < r.solutions.size(); ++b) {
      EXPECT_GT((r.solutions[a] - r.solutions[b]).cwiseAbs().maxCoeff(), options.distinct_rad);
    }
  }
  // Deterministic: the same call, the same solutions.
  const IkResult again = solve_ik(chain, target, seeds, options);
  for (std::size_t i = 0; i < r.solutions.size(); ++i) EXPECT_EQ(r.solutions[i], again.solutions[i]);
}

void expect_urdf_error(const fs::path& path, const std::string& phrase, const UrdfOptions& options = {}) {
  try {
    read_urdf_chain(path, options);
    ADD_FAILURE() << "read; wanted '" << phrase << "'";
  } catch (const CellError& e) {
    EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

std::string six_joints(const std::string& extra_joint_attributes = "", const std::string& link6 = "<link name=\"l6\"/>") {
  std::string urdf = "<robot name=\"arm\"><link name=\"base\"/>";
  for (int i = 1; i <= 6; ++i) {
    urdf += "<joint name=\"j" + std::to_string(i) + "\" type=\"revolute\"><parent link=\"" +
            (i == 1 ? std::string("base") : "l" + std::to_string(i - 1)) + "\"/><child link=\"l" + std::to_string(i) +
            "\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/><limit lower=\"-3\" upper=\"3\" velocity=\"2\" effort=\"10\"/>" +
            (i == 3 ? extra_joint_attributes : "") + "</joint>";
    if (i < 6) urdf += "<link name=\"l" + std::to_string(i) + "\"/>";
  }
  return urdf + link6 + "</robot>";
}

UrdfOptions links(const std::string& base, const std::string& tip) {
  UrdfOptions o;
  o.base_link = base;
  o.tip_link = tip;
  return o;
}

UrdfOptions package(const std::string& name, const fs::path& dir) {
  UrdfOptions o;
  o.packages[name] = dir;
  return o;
}

TEST(SerialChain, BadUrdfsNameTheElement) {
  test::TempDir dir;
  test::write_text(dir / "good.urdf", six_joints());
  EXPECT_EQ(read_urdf_chain(dir / "good.urdf").dof(), 6);
  test::write_text(dir / "broken.urdf", "<robot name=\"x\"><link name=\"a\"></robot>");
  expect_urdf_error(dir / "broken.urdf", "is not a valid URDF");
  expect_urdf_error(dir / "missing.urdf", "cannot be opened");
  fs::create_directory(dir / "folder.urdf");
  expect_urdf_error(dir / "folder.urdf", "it is not a file");
  expect_urdf_error("/dev/zero", "it is not a file");
  expect_urdf_error(dir / "good.urdf", "has no link 'flange' (the cell's robot.tip_link)", links("", "flange"));
  expect_urdf_error(dir / "good.urdf", "has no link 'world'", links("world", ""));
  expect_urdf_error(dir / "good.urdf", "link 'l2' does not descend from link 'l4'", links("l4", "l2"));
  test::write_text(dir / "mimic.urdf", six_joints("<mimic joint=\"j2\"/>"));
  expect_urdf_error(dir / "mimic.urdf", "joint 'j3' mimics joint 'j2'");
  std::string floating = six_joints();
  floating.replace(floating.find("\"j4\" type=\"revolute\""), 20, "\"j4\" type=\"floating\"");
  test::write_text(dir / "floating.urdf", floating);
  expect_urdf_error(dir / "floating.urdf", "joint 'j4' is floating");
  expect_urdf_error(dir / "good.urdf", "has 3 moving joints; coverpath plans arms of 6 or 7", links("", "l3"));
  test::write_text(dir / "mesh.urdf",
                   six_joints("", "<link name=\"l6\"><collision><geometry><mesh filename=\"package://arm_description/"
                                  "meshes/l6.stl\"/></geometry></collision></link>"));
  expect_urdf_error(dir / "mesh.urdf", "package 'arm_description' is not in the cell's robot.packages");
  fs::create_directories(dir / "pkg" / "meshes");
  expect_urdf_error(dir / "mesh.urdf", "which is not a file", package("arm_description", dir / "pkg"));
  test::write_text(dir / "pkg" / "meshes" / "l6.stl", "solid x\nendsolid x\n");
  const SerialChain with_mesh = read_urdf_chain(dir / "mesh.urdf", package("arm_description", dir / "pkg"));
  ASSERT_EQ(with_mesh.shapes.size(), 1u);
  EXPECT_EQ(with_mesh.shapes[0].kind, LinkShape::Kind::kMesh);
  EXPECT_EQ(with_mesh.shapes[0].joint, 5);
  EXPECT_EQ(with_mesh.shapes[0].mesh, dir / "pkg" / "meshes" / "l6.stl");
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

// A cell naming the example IRB 120 by its URDF, in a temporary folder.
fs::path urdf_cell(const test::TempDir& dir, const std::string& robot_keys, const std::string& rest = "") {
  const fs::path cell = dir / "cell.yaml";
  test::write_text(cell, "robot:\n  urdf: " + (robots_dir() / "abb_irb120.urdf").string() + "\n" + robot_keys + rest);
  return cell;
}

TEST(UrdfCell, ReadsTheArmItsLimitsAndItsBodies) {
  test::TempDir dir;
  const CellFile file = read_cell_file(urdf_cell(dir, "  max_acceleration: 3.5\n"));
  const ArmModel& arm = file.cell.robot;
  ASSERT_NE(arm.chain, nullptr);
  EXPECT_TRUE(arm.numeric());
  EXPECT_EQ(arm.name, "abb_irb120");
  EXPECT_NEAR(arm.upper[0], 165.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(arm.lower[2], -90.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(arm.max_velocity[5], 420.0 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(arm.max_acceleration[3], 3.5);
  EXPECT_EQ(arm.joint_names()[0], "joint1");
  // A capsule per shape, in the frames joint_frames() gives; the wrist's
  // shapes that always meet (links 4 and 6 share the wrist centre) are allowed.
  EXPECT_EQ(file.cell.links.size(), arm.chain->shapes.size());
  EXPECT_FALSE(file.cell.allowed_contacts.empty());
  for (const LinkCapsule& c : file.cell.links) EXPECT_GE(c.link, 0) << c.name;
  // FK through joint_frames is the chain's, and IK through the arm solves it.
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q = random_joints(*arm.chain, rng);
    const Joints q6 = q;
    const Eigen::Isometry3d flange = forward_kinematics(arm, q6);
    EXPECT_LT(pose_distance(flange, chain_fk(*arm.chain, q)), 1e-15);
    const std::vector<Joints> solutions = inverse_kinematics(arm, flange);
    ASSERT_FALSE(solutions.empty());
    for (const Joints& s : solutions) EXPECT_LT(pose_distance(forward_kinematics(arm, s), flange), 1e-9);
  }
}

// The 7-axis Panda through the planner's interface: a pose has a curve of
// solutions (the elbow swings about the shoulder–wrist line), and asking for
// several gives distinct points along it, all within the limits; the home
// seed's neighbour comes first.
TEST(UrdfCell, APandaGivesSeveralSolutionsAlongItsSelfMotion) {
  test::TempDir dir;
  const fs::path cell = dir / "panda.yaml";
  test::write_text(cell, "robot:\n  urdf: " + (robots_dir() / "franka_panda.urdf").string() +
                             "\nhome: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\n");
  const Cell panda = read_cell_file(cell).cell;
  const ArmModel& arm = panda.robot;
  ASSERT_EQ(arm.dof(), 7);
  EXPECT_TRUE(arm.numeric());
  EXPECT_EQ(arm.joint_names().size(), 7u);
  EXPECT_EQ(joint_frames(arm, panda.home)[7].matrix(), forward_kinematics(arm, panda.home).matrix());
  std::mt19937_64 rng(17);
  int several = 0;
  double worst = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    const Joints q = random_joints(*arm.chain, rng);
    const Eigen::Isometry3d flange = forward_kinematics(arm, q);
    const std::vector<Joints> solutions = inverse_kinematics(arm, flange, 0.0, std::span<const Joints>(&q, 1), 8);
    ASSERT_FALSE(solutions.empty()) << trial;
    EXPECT_LT((solutions.front() - q).cwiseAbs().maxCoeff(), 1e-6) << "the seed's own solution first";
    several += solutions.size() >= 4 ? 1 : 0;
    for (std::size_t i = 0; i < solutions.size(); ++i) {
      const Joints& s = solutions[i];
      ASSERT_EQ(s.size(), 7);
      worst = std::max(worst, pose_distance(forward_kinematics(arm, s), flange));
      EXPECT_TRUE(((s - arm.lower).array() >= 0.0).all() && ((arm.upper - s).array() >= 0.0).all()) << trial;
      for (std::size_t k = 0; k < i; ++k) EXPECT_GT((s - solutions[k]).cwiseAbs().maxCoeff(), 0.1) << trial;
    }
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GE(several, 90) << "of 100 poses with four or more distinct solutions";
}

TEST(UrdfCell, TheUrdfUr3eMayKeepTheClosedFormButAnotherArmMayNot) {
  test::TempDir dir;
  const fs::path ur = dir / "ur.yaml";
  test::write_text(ur, "robot:\n  urdf: " + (robots_dir() / "ur3e.urdf").string() + "\n  ik: ur3e\n");
  const ArmModel arm = read_cell_file(ur).cell.robot;
  EXPECT_FALSE(arm.numeric());
  // Its IK is the closed form's: the same branches as the built-in UR3e's.
  const Joints q = (Joints(6) << 0.3, -1.2, 1.1, -0.4, 0.9, 0.2).finished();
  const Eigen::Isometry3d flange = forward_kinematics(arm, q);
  const std::vector<Joints> ours = inverse_kinematics(arm, flange), closed = inverse_kinematics(ur_model("ur3e"), flange);
  ASSERT_EQ(ours.size(), closed.size());
  EXPECT_GE(ours.size(), 4u);
  for (std::size_t i = 0; i < ours.size(); ++i) EXPECT_EQ(ours[i], closed[i]);
  try {
    read_cell_file(urdf_cell(dir, "  ik: ur3e\n"));
    ADD_FAILURE() << "an IRB 120 read as a UR3e";
  } catch (const CellError& e) {
    EXPECT_NE(std::string(e.what()).find("it is another arm"), std::string::npos) << e.what();
  }
}

TEST(UrdfCell, BadRobotKeysAreClearErrors) {
  test::TempDir dir;
  const std::map<std::string, std::string> cases = {
      {"robot:\n  base_link: base_link\n", "'robot.urdf' is missing"},
      {"robot:\n  urdf: " + (robots_dir() / "franka_panda.urdf").string() + "\n  ik: ur3e\n", "closed form of 6 joints"},
      {"robot:\n  urdf: " + (robots_dir() / "franka_panda.urdf").string() + "\nhome: [0, 0, 0, 0, 0, 0]\n",
       "one per joint"},
      {"robot:\n  urdf: nowhere.urdf\n", "cannot be opened"},
      {"robot:\n  urdf: " + (robots_dir() / "abb_irb120.urdf").string() + "\n  disable_collisions: [[link2, elbow]]\n",
       "names 'elbow', which is no link"},
      {"robot:\n  urdf: " + (robots_dir() / "abb_irb120.urdf").string() + "\n  tip: flange\n", "'robot.tip'"},
  };
  for (const auto& [yaml, phrase] : cases) {
    const fs::path cell = dir / "bad.yaml";
    test::write_text(cell, yaml);
    try {
      read_cell_file(cell);
      ADD_FAILURE() << yaml;
    } catch (const CellError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  }
}

// An SRDF's disabled pairs join the cell's: every body of the two links is
// left out of the self test, pairs of links without bodies on the chain are
// passed over, and a file that is not this robot's SRDF is refused by line.
TEST(UrdfCell, AnSrdfsDisabledPairsAreHonoured) {
  test::TempDir dir;
  const std::string urdf = (robots_dir() / "franka_panda.urdf").string();
  const std::string home = "home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\n";
  auto allowed = [&](const std::string& robot_keys) {
    const fs::path cell = dir / "panda.yaml";
    test::write_text(cell, "robot:\n  urdf: " + urdf + "\n" + robot_keys + home);
    return read_cell_file(cell).cell.allowed_contacts;
  };
  const auto plain = allowed("");
  for (const auto& [x, y] : plain) std::printf("[srdf] sampled as always touching: %s / %s\n", x.c_str(), y.c_str());
  auto has = [](const auto& list, const std::string& x, const std::string& y) {
    return std::find(list.begin(), list.end(), std::make_pair(x, y)) != list.end();
  };
  ASSERT_FALSE(has(plain, "link2", "link4"));  // its sphere is clear of link4; its cylinder is not
  test::write_text(dir / "panda.srdf",
                   "<?xml version=\"1.0\"?>\n<robot name=\"franka_panda\">\n"
                   "  <disable_collisions link1=\"link2\" link2=\"link4\" reason=\"Never\"/>\n"
                   "  <disable_collisions link1=\"flange\" link2=\"base_link\" reason=\"Never\"/>\n</robot>\n");
  const auto with = allowed("  srdf: panda.srdf\n");
  EXPECT_TRUE(has(with, "link2", "link4"));
  EXPECT_TRUE(has(with, "link2#2", "link4")) << "every body of the two links";
  EXPECT_EQ(with.size(), plain.size() + 4) << "link2 and link4 have two bodies each; the flange has none";
  // The example SRDF loads with the example cell.
  const Cell example = read_cell_file(fs::path(COVERPATH_SOURCE_DIR) / "examples" / "cell_urdf_panda.yaml").cell;
  EXPECT_EQ(example.robot.dof(), 7);

  const std::map<std::string, std::string> bad = {
      {"<robot name=\"franka_panda\">\n  <disable_collisions link1=\"link2\"/>\n</robot>\n", "bad.srdf:2: <disable_collisions> needs both"},
      {"<robot name=\"franka_panda\">\n\n  <disable_collisions link1=\"link2\" link2=\"gripper\"/>\n</robot>\n",
       "bad.srdf:3: <disable_collisions> names the link 'gripper'"},
      {"<robot name=\"ur3e\"/>\n", "describes the robot 'ur3e'"},
      {"<semantic/>\n", "its root element must be <robot>"},
      {"<robot name=\"franka_panda\">\n  <disable_collisions link1=\"link2\" link2=\"link4\">\n</robot>\n",
       "is not well-formed XML"},
  };
  for (const auto& [text, phrase] : bad) {
    test::write_text(dir / "bad.srdf", text);
    try {
      allowed("  srdf: bad.srdf\n");
      ADD_FAILURE() << text;
    } catch (const CellError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  }
  try {
    allowed("  srdf: missing.srdf\n");
    ADD_FAILURE() << "a missing SRDF";
  } catch (const CellError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.srdf: cannot be opened"), std::string::npos) << e.what();
  }
}

// A box and a mesh body keep their own shapes inside their capsules: an
// obstacle inside the capsule but clear of the shape is free (the capsule
// alone would call it a collision), one within the cell's margin of the
// shape collides, and the mesh's URDF scale is honoured.
TEST(UrdfCell, BoxAndMeshBodiesAreTestedByTheirOwnShapes) {
  test::TempDir dir;
  // A slab of 0.12 × 0.08 × 0.006 m as a unit cube scaled by the URDF.
  test::write_stl_binary(dir / "slab.stl", test::make_cube(1.0));
  std::string urdf;
  {
    std::ifstream in(robots_dir() / "abb_irb120.urdf");
    std::ostringstream text;
    text << in.rdbuf();
    urdf = text.str();
  }
  const std::string slab = "<collision><origin xyz=\"0 0 0.05\" rpy=\"0 0 0\"/><geometry>";
  const std::size_t link6 = urdf.find("<link name=\"link6\">");
  ASSERT_NE(link6, std::string::npos);
  urdf.insert(link6 + std::string("<link name=\"link6\">").size(),
              "\n    " + slab + "<box size=\"0.12 0.08 0.006\"/></geometry></collision>");
  const std::size_t link5 = urdf.find("<link name=\"link5\">");
  ASSERT_NE(link5, std::string::npos);
  urdf.insert(link5 + std::string("<link name=\"link5\">").size(),
              "\n    " + slab + "<mesh filename=\"slab.stl\" scale=\"0.12 0.08 0.006\"/></geometry></collision>");
  test::write_text(dir / "arm.urdf", urdf);
  test::write_text(dir / "cell.yaml", "robot:\n  urdf: arm.urdf\nhome: [0, 0, 0, 0, 1.0, 0]\ncollision_margin_m: 0.005\n");
  const Cell cell = read_cell_file(dir / "cell.yaml").cell;
  std::vector<std::size_t> exact;
  for (std::size_t k = 0; k < cell.links.size(); ++k) {
    if (cell.links[k].exact) exact.push_back(k);
  }
  ASSERT_EQ(exact.size(), 2u) << "the box and the mesh; spheres and cylinders are their capsules";
  const TriMesh ball = test::make_icosphere(1, 0.01);  // the part, far off
  const TriMesh part(Vertices(ball.vertices().rowwise() + Eigen::RowVector3d(2.0, 2.0, 2.0)), Faces(ball.faces()));
  RobotOptions options;
  ASSERT_EQ(CollisionChecker(cell, part, options).explain(cell.home), "");
  const ArmFrames frames = joint_frames(cell.robot, cell.home);
  for (const std::size_t k : exact) {
    const LinkCapsule& body = cell.links[k];
    const bool box = body.exact->kind == ExactShape::Kind::kBox;
    // The shape's top face (z) in its own frame, and a point above its middle-right.
    const double top = box ? 0.003 : 0.006;
    const Eigen::Vector3d over = box ? Eigen::Vector3d(0.04, 0.0, 0.0) : Eigen::Vector3d(0.10, 0.04, 0.0);
    const Eigen::Isometry3d shape = frames[static_cast<std::size_t>(body.frame)] * body.exact->pose;
    auto with_cube_at = [&](double gap) {
      Cell c = cell;
      Obstacle o;
      o.name = "cube";
      o.shape = Obstacle::Shape::kBox;
      o.size = Eigen::Vector3d::Constant(0.01);
      o.pose = shape * Eigen::Translation3d(over + Eigen::Vector3d(0, 0, top + gap + 0.005));
      c.obstacles.push_back(o);
      return c;
    };
    const Cell clear = with_cube_at(0.02), close = with_cube_at(0.003);
    EXPECT_EQ(CollisionChecker(clear, part, options).explain(cell.home), "") << body.name;
    EXPECT_EQ(CollisionChecker(close, part, options).explain(cell.home), body.name + " / cube");
    Cell enveloped = clear;
    enveloped.links[k].exact = nullptr;  // the capsule alone reaches the cube
    EXPECT_EQ(CollisionChecker(enveloped, part, options).explain(cell.home), body.name + " / cube");
  }
}

// The whole pipeline with the URDF IRB 120: every kept viewpoint's dwell
// configuration puts the nozzle tip where the plan says, within the limits.
TEST(UrdfCell, AnIrb120PlansABall) {
  test::TempDir dir;
  const fs::path mesh = dir / "ball.ply";
  test::write_ply_binary(mesh, test::make_icosphere(3, 0.03));
  PlanOptions options;
  options.read.units = Units::kMetres;
  options.segment.num_clusters = 24;
  CellFile file = read_cell_file(urdf_cell(dir, "", "home: [0, 0, 0, 0, 1.0, 0]\n"));
  options.cell = file.cell;
  options.robot = file.robot;
  const PlanResult result = run_plan(mesh, options);
  ASSERT_TRUE(result.robot.has_value());
  const RobotPlan& plan = *result.robot;
  EXPECT_GT(plan.reachable + plan.corrected, 18);
  EXPECT_GT(result.delivered_coverage->coverage_pct, 50.0);
  const ArmModel& arm = options.cell.robot;
  for (const std::int32_t c : plan.order) {
    const RobotViewpoint& v = plan.viewpoints[static_cast<std::size_t>(c)];
    const Eigen::Isometry3d tcp = chain_fk(*arm.chain, v.configuration) * Eigen::Translation3d(0, 0, options.cell.tool.length_m);
    EXPECT_LT((tcp.translation() - v.tcp_in_base.translation()).norm(), 1e-6) << c;
    EXPECT_TRUE(((v.configuration - arm.lower).array() >= -1e-12).all() && ((arm.upper - v.configuration).array() >= -1e-12).all());
  }
  const Json trajectory = trajectory_to_json(plan, options.cell);
  EXPECT_EQ(trajectory.dump().find("shoulder_pan_joint"), std::string::npos);
  EXPECT_NE(trajectory.dump().find("joint6"), std::string::npos);
}

}  // namespace
}  // namespace coverpath
