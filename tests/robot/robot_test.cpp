// The robot stage: the cell file, collision checking, timing and the plan,
// each checked by a property that could fail.
#include "coverpath/core/exceptions.h"
#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/robot/robot_io.h"
#include "coverpath/robot/robot_plan.h"
#include "coverpath/robot/time_optimal.h"
#include "robot/detail/joint_planner.h"
#include "robot/detail/layered_graph.h"
#include "robot/detail/motion.h"
#include "robot/detail/segment_distance.h"
#include "robot/detail/transitions.h"
#include "support/fixtures.h"
#include "support/small_run.h"

#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <optional>
#include <random>

namespace coverpath {
namespace {

// ---- cell file ---------------------------------------------------------

// Planner settings for a watertight part and for an open one.
const RobotOptions kClosed{.part_closed = true};
const RobotOptions kOpen{};

TEST(Cell, DefaultIsThePapersSetUp) {
  const Cell cell = default_cell();
  EXPECT_EQ(cell.robot.name, "ur3e");
  EXPECT_EQ(cell.part_position_m, Eigen::Vector3d(0.24, 0.20, 0.08));
  ASSERT_EQ(cell.obstacles.size(), 1u);
  EXPECT_EQ(cell.obstacles[0].name, "table");
  EXPECT_NEAR(cell.obstacles[0].pose.translation().z() + 0.5 * cell.obstacles[0].size.z(), 0.0, 1e-15);
  EXPECT_EQ(RobotOptions{}.rotation_steps, 12);
  EXPECT_TRUE(cell.setups.empty());
  EXPECT_FALSE(cell.setup_search.enabled);
  // The part's bounding-box bottom centre lands where the cell says.
  const TriMesh box = test::make_cube(2.0);
  const TriMesh moved(box.vertices().rowwise() + Eigen::RowVector3d(-1, -2, -3), box.faces());
  const Eigen::Isometry3d t = cell.part_pose(moved);
  EXPECT_NEAR((t * Eigen::Vector3d(0, -1, -3) - cell.part_position_m).norm(), 0.0, 1e-15);
}

// A turned part rests on its holder: the lowest point of the rotated part
// itself (not of its rotated bounding box) is at part.position's height.
TEST(Cell, ATurnedPartRestsOnItsHolder) {
  Cell cell = default_cell();
  cell.part_rpy_rad = Eigen::Vector3d(M_PI / 4, 0.3, -0.7);
  const TriMesh ball = test::make_icosphere(3, 0.03);
  const Eigen::Isometry3d t = cell.part_pose(ball);
  Eigen::AlignedBox3d placed;
  for (std::int32_t v = 0; v < ball.num_vertices(); ++v) placed.extend(t * ball.vertex(v));
  EXPECT_NEAR(placed.min().z(), cell.part_position_m.z(), 1e-12);
  EXPECT_NEAR(0.5 * (placed.min().x() + placed.max().x()), cell.part_position_m.x(), 1e-12);
  EXPECT_NEAR(0.5 * (placed.min().y() + placed.max().y()), cell.part_position_m.y(), 1e-12);
}

TEST(Cell, ReadsEveryKeyAndNamesBadOnes) {
  test::TempDir dir;
  test::write_text(dir / "cell.yaml",
                   "robot: ur5e\ncollision_margin_m: 0.01\nbase: {xyz: [0, 0, 0.1]}\n"
                   "part: {position: [0.4, 0.1, 0.05], rpy: [1.5707963, 0, 0], holder: false}\n"
                   "tool: {length: 0.2, radius: 0.015}\n"
                   "obstacles:\n  - {name: wall, box: [0.02, 1, 1], xyz: [-0.4, 0, 0.5]}\n"
                   "  - {name: post, cylinder: {radius: 0.05, length: 0.3}, xyz: [0.3, -0.3, 0.15]}\n"
                   "theta_r: 0.9\nrotation_steps: 8\ndwell_s: 1.5\nspeed_scale: 0.5\nseed: 7\n");
  const CellFile file = read_cell_file(dir / "cell.yaml");
  const Cell& cell = file.cell;
  EXPECT_EQ(cell.robot.name, "ur5e");
  EXPECT_DOUBLE_EQ(cell.collision_margin_m, 0.01);
  EXPECT_FALSE(cell.holder);
  EXPECT_DOUBLE_EQ(cell.tool.length_m, 0.2);
  ASSERT_EQ(cell.obstacles.size(), 2u);
  // Obstacles are given in the world and kept in the base frame (base 0.1 m up).
  EXPECT_NEAR(cell.obstacles[0].pose.translation().z(), 0.4, 1e-15);
  EXPECT_EQ(cell.obstacles[1].shape, Obstacle::Shape::kCylinder);
  EXPECT_EQ(file.robot.rotation_steps, 8);
  EXPECT_DOUBLE_EQ(file.robot.theta_r_rad, 0.9);
  EXPECT_EQ(file.robot.seed, 7u);
  EXPECT_DOUBLE_EQ(cell.speed_scale, 0.5);

  auto expect_error = [&](const std::string& text, const std::string& key) {
    test::write_text(dir / "bad.yaml", text);
    try {
      read_cell(dir / "bad.yaml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const CellError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadCell);
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    }
  };
  expect_error("tool: {lenght: 0.2}\n", "tool.lenght");
  expect_error("rotation_steps: 0\n", "rotation_steps");
  expect_error("planner_checks: 0\n", "planner_checks");
  expect_error("insertion_searches: -1\n", "insertion_searches");
  expect_error("robot: ur4\n", "robot");
  expect_error("part: {position: [1, 2]}\n", "part.position");
  expect_error("obstacles:\n  - {name: x, box: [1, 1, 1], cylinder: {radius: 1, length: 1}}\n", "obstacles[0]");
  expect_error("theta_r: [1\n", "YAML");
  expect_error("home: [0, 0, 4, 0, 0, 0]\n", "home");
  EXPECT_THROW(read_cell(dir / "missing.yaml"), CellError);
}

TEST(Cell, TheExampleFileIsTheDefault) {
  const CellFile file = read_cell_file(std::filesystem::path(COVERPATH_SOURCE_DIR) / "examples" / "cell.yaml");
  const Cell& example = file.cell;
  const Cell d = default_cell();
  const RobotOptions o;
  EXPECT_EQ(example.robot.name, d.robot.name);
  EXPECT_EQ(example.part_position_m, d.part_position_m);
  EXPECT_EQ(example.home, d.home);
  EXPECT_DOUBLE_EQ(file.robot.theta_r_rad, o.theta_r_rad);
  EXPECT_DOUBLE_EQ(file.robot.check_step_rad, o.check_step_rad);
  EXPECT_DOUBLE_EQ(file.robot.planner_range_rad, o.planner_range_rad);
  EXPECT_DOUBLE_EQ(file.robot.planner_time_s, o.planner_time_s);
  EXPECT_EQ(file.robot.planner_checks, o.planner_checks);
  EXPECT_EQ(file.robot.insertion_searches, o.insertion_searches);
  EXPECT_EQ(file.robot.rotation_steps, o.rotation_steps);
  EXPECT_EQ(file.robot.seed, o.seed);
  EXPECT_EQ(example.setups.size(), d.setups.size());
  EXPECT_EQ(example.setup_search.enabled, d.setup_search.enabled);
  ASSERT_EQ(example.obstacles.size(), d.obstacles.size());
  EXPECT_TRUE(example.obstacles[0].pose.isApprox(d.obstacles[0].pose));
  EXPECT_EQ(example.obstacles[0].size, d.obstacles[0].size);
}

// ---- collision -----------------------------------------------------------

TEST(Collision, SegmentDistanceAgreesWithFclCapsules) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2), r(0.005, 0.05);
  fcl::CollisionRequestd request;
  request.gjk_solver_type = fcl::GST_INDEP;
  int decided = 0, hits = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const Eigen::Vector3d p0(u(rng), u(rng), u(rng)), p1(u(rng), u(rng), u(rng));
    const Eigen::Vector3d q0(u(rng), u(rng), u(rng)), q1(u(rng), u(rng), u(rng));
    const double ra = r(rng), rb = r(rng);
    const double d = std::sqrt(detail::segment_distance_squared(p0, p1, q0, q1));
    // The distance is a true minimum: no sampled pair of points is closer.
    for (int k = 0; k <= 20; ++k)
      for (int l = 0; l <= 20; ++l) {
        const Eigen::Vector3d x = p0 + (p1 - p0) * (k / 20.0), y = q0 + (q1 - q0) * (l / 20.0);
        ASSERT_LE(d, (x - y).norm() + 1e-12);
      }
    if (std::abs(d - (ra + rb)) < 1e-4) continue;  // touching: either answer is fine
    auto capsule = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) {
      fcl::Transform3d t = fcl::Transform3d::Identity();
      t.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a).toRotationMatrix();
      t.translation() = 0.5 * (a + b);
      return fcl::CollisionObjectd(std::make_shared<fcl::Capsuled>(radius, (b - a).norm()), t);
    };
    const auto ca = capsule(p0, p1, ra), cb = capsule(q0, q1, rb);
    fcl::CollisionResultd result;
    fcl::collide(&ca, &cb, request, result);
    EXPECT_EQ(result.isCollision(), d < ra + rb) << "trial " << trial << " distance " << d;
    ++decided;
    hits += d < ra + rb;
  }
  EXPECT_GT(decided, 3900);
  EXPECT_GT(hits, 100);
  EXPECT_LT(hits, decided - 100);
}

Cell bare_cell() {
  Cell cell = default_cell();
  cell.obstacles.clear();
  cell.holder = false;
  return cell;
}

// An 8 cm box around the wrist (joint 5) of the arm in configuration q.
// A tiny part 3 m away: a cell where only the arm, the table and the
// obstacles matter.
TriMesh far_away_part() {
  const TriMesh far = test::make_icosphere(1, 0.01);
  return TriMesh(far.vertices().rowwise() + Eigen::RowVector3d(3, 3, 3), far.faces());
}

void box_at_wrist(Cell& cell, const Joints& q) {
  Obstacle box;
  box.name = "box";
  box.size = Eigen::Vector3d(0.08, 0.08, 0.08);
  box.pose.translation() = joint_frames(cell.robot, q)[4].translation();
  cell.obstacles.push_back(box);
}

// Every model's default home is free of itself and the table (the UR5e's
// and UR10e's capsules, once scaled by reach, met at the wrist), and each
// wrist capsule is thinner than the forearm's.
TEST(Collision, EveryModelIsFreeAtItsDefaultHome) {
  const TriMesh away = far_away_part();
  for (const char* name : {"ur3e", "ur5e", "ur10e"}) {
    Cell cell = default_cell();
    cell.robot = ur_model(name);
    cell.links = ur_link_capsules(cell.robot);
    const CollisionChecker checker(cell, away, kClosed);
    EXPECT_FALSE(checker.in_collision(cell.home)) << name << ": " << checker.explain(cell.home);
    double forearm = 0.0;
    for (const LinkCapsule& c : cell.links)
      if (c.name == "forearm") forearm = c.radius;
    for (const LinkCapsule& c : cell.links) {
      if (c.name.rfind("wrist", 0) == 0) {
        EXPECT_LT(c.radius, forearm) << name << " " << c.name;
      }
    }
  }
}

TEST(Collision, TableBoxPartAndInsideTests) {
  const TriMesh away = far_away_part();
  const Cell table = default_cell();
  const CollisionChecker with_table(table, away, kClosed);
  EXPECT_FALSE(with_table.in_collision(table.home)) << with_table.explain(table.home);
  // Shoulder lifted down through the table top.
  Joints down = table.home;
  down[1] = 0.6;
  EXPECT_TRUE(with_table.in_collision(down));
  EXPECT_NE(with_table.explain(down).find("table"), std::string::npos) << with_table.explain(down);
  // Elbow folded back onto the arm: self-collision.
  Joints folded = table.home;
  folded[2] = 3.1;
  EXPECT_TRUE(with_table.in_collision(folded)) << "folded elbow";

  // A closed 4 m box around the whole arm: no surface touches it, yet every
  // link is inside the part.
  const TriMesh big = test::make_cube(4.0);
  const TriMesh around(big.vertices().rowwise() - Eigen::RowVector3d(2, 2, 2), big.faces());
  const Cell bare = bare_cell();
  const CollisionChecker inside(bare, around, kClosed);
  EXPECT_TRUE(inside.in_collision(bare.home));
  EXPECT_NE(inside.explain(bare.home).find("inside part"), std::string::npos) << inside.explain(bare.home);
  const CollisionChecker open(bare, around, kOpen);  // an open part has no inside
  EXPECT_FALSE(open.in_collision(bare.home));
  EXPECT_GT(inside.checks(), 0);
}

// The collision margin pads every body against obstacles: a small box half a
// margin off a link's surface collides, one two margins off does not touch
// that link.
TEST(Collision, TheMarginPadsEveryLinkAgainstObstacles) {
  const TriMesh away = far_away_part();
  const Cell bare = bare_cell();
  const auto frames = joint_frames(bare.robot, bare.home);
  const double margin = bare.collision_margin_m;
  ASSERT_GT(margin, 0.0);
  int probed = 0;
  for (const LinkCapsule& link : bare.links) {
    if (link.name == "base" || (link.b - link.a).norm() < 1e-6) continue;
    SCOPED_TRACE(link.name);
    const Eigen::Vector3d a = frames[link.frame] * link.a, b = frames[link.frame] * link.b;
    const Eigen::Vector3d mid = 0.5 * (a + b), axis = (b - a).normalized();
    // Sideways, away from the base's vertical axis where the other links are.
    Eigen::Vector3d out = Eigen::Vector3d(mid.x(), mid.y(), 0.0);
    if (out.norm() < 1e-3) out = Eigen::Vector3d::UnitX();
    out = (out - out.dot(axis) * axis).normalized();
    if (!out.allFinite() || out.norm() < 0.5) continue;
    for (const double gap : {0.5 * margin, 2.0 * margin}) {
      Cell cell = bare;
      Obstacle probe;
      probe.name = "probe";
      probe.size = Eigen::Vector3d::Constant(0.004);
      probe.pose.translation() = mid + (link.radius + gap + 0.002) * out;
      cell.obstacles.push_back(probe);
      const CollisionChecker checker(cell, away, kClosed);
      const std::string hit = checker.explain(cell.home);
      if (gap < margin) {
        EXPECT_NE(hit.find("probe"), std::string::npos) << "gap " << gap << ": " << hit;
      } else {
        EXPECT_EQ(hit.find(link.name + " / probe"), std::string::npos) << "gap " << gap << ": " << hit;
      }
    }
    ++probed;
  }
  EXPECT_GE(probed, 4);
}

TEST(Collision, TheToolPretestNeverRejectsAFreeConfiguration) {
  // A ball part in front of the arm; random flange poses around it.
  const TriMesh ball = test::make_icosphere(3, 0.05);
  const TriMesh part(ball.vertices().rowwise() + Eigen::RowVector3d(0.25, 0.15, 0.10), ball.faces());
  const Cell cell = default_cell();
  const CollisionChecker checker(cell, part, kClosed);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  int pretest_hits = 0, solutions = 0;
  for (int trial = 0; trial < 600; ++trial) {
    Eigen::Isometry3d flange = Eigen::Isometry3d::Identity();
    flange.linear() = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    flange.translation() = Eigen::Vector3d(0.25, 0.15, 0.10) + 0.25 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const bool hit = checker.tool_in_collision(flange);
    pretest_hits += hit;
    for (const Joints& q : inverse_kinematics(cell.robot, flange)) {
      ++solutions;
      if (hit) {
        EXPECT_TRUE(checker.in_collision(q)) << "trial " << trial;
      }
    }
  }
  EXPECT_GT(pretest_hits, 30);
  EXPECT_GT(solutions, 300);
}

// ---- timing ----------------------------------------------------------------

TEST(Trajectory, TrapezoidsKeepEveryLimitAndMeetTheEnds) {
  const ArmModel ur3e = ur_model("ur3e");
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3, 3);
  std::vector<TimedMove> moves;
  double t = 0.0;
  Joints at = Joints::Zero(6);
  for (int k = 0; k < 30; ++k) {
    Joints next(6);
    for (int j = 0; j < 6; ++j) next[j] = k % 3 == 0 ? at[j] + 1e-3 * u(rng) : u(rng);  // short and long moves
    moves.push_back(time_move(at, next, ur3e.max_velocity, ur3e.max_acceleration, t));
    t += moves.back().duration_s;
    at = next;
  }
  for (const TimedMove& m : moves) {
    const JointState a = sample(moves, m.start_s), b = sample(moves, m.start_s + m.duration_s - 1e-12);
    EXPECT_NEAR((a.position - m.from).norm(), 0.0, 1e-12);
    EXPECT_NEAR((b.position - m.to).norm(), 0.0, 1e-9);
    EXPECT_NEAR(a.velocity.norm(), 0.0, 1e-12);
    // One joint is at its limit of speed or acceleration: the move is as fast as allowed.
    double worst = 0.0;
    const int n = 400;
    for (int i = 0; i <= n; ++i) {
      const double ti = m.start_s + m.duration_s * i / n;
      const JointState s = sample(moves, ti);
      for (int j = 0; j < 6; ++j) {
        EXPECT_LE(std::abs(s.velocity[j]), ur3e.max_velocity[j] * (1 + 1e-9));
        EXPECT_LE(std::abs(s.acceleration[j]), ur3e.max_acceleration[j] * (1 + 1e-9));
        worst = std::max({worst, std::abs(s.velocity[j]) / ur3e.max_velocity[j],
                          std::abs(s.acceleration[j]) / ur3e.max_acceleration[j]});
      }
      if (i > 0) {  // velocities are the positions' derivative
        const double h = m.duration_s / n;
        const Joints numeric = (s.position - sample(moves, ti - h).position) / h;
        const Joints mid = sample(moves, ti - 0.5 * h).velocity;
        // Exact on a quadratic piece; across a corner off by at most a·h/4.
        EXPECT_LE((numeric - mid).cwiseAbs().maxCoeff(), 1e-9 + 0.25 * h * 2.0 * ur3e.max_acceleration.maxCoeff());
      }
    }
    EXPECT_GT(worst, 1.0 - 1e-9);
  }
  const auto times = sample_times(moves, 0.1);
  EXPECT_TRUE(std::is_sorted(times.begin(), times.end()));
  for (std::size_t k = 1; k < times.size(); ++k) EXPECT_LE(times[k] - times[k - 1], 0.1 + 1e-12);
}

// ---- the plan ---------------------------------------------------------------

using test::small_run;
using test::SmallRun;

// Every move of the trajectory, re-checked 10× finer than the planner's step.
void expect_dense_free(const std::vector<TimedMove>& moves, const Cell& cell, const CollisionChecker& checker) {
  for (const TimedMove& m : moves) {
    for (const Joints& q : test::dense_configurations(moves, m, 0.1 * RobotOptions{}.check_step_rad,
                                                      cell.robot.max_velocity.maxCoeff())) {
      ASSERT_FALSE(checker.in_collision(q)) << checker.explain(q) << " at t " << m.start_s;
      for (int j = 0; j < 6; ++j) {
        ASSERT_GE(q[j], cell.robot.lower[j] - 1e-12);
        ASSERT_LE(q[j], cell.robot.upper[j] + 1e-12);
      }
    }
  }
}

TEST(RobotPlan, SmallBallEndToEndPassesTheDenseRecheck) {
  const SmallRun run = small_run(0.03, 24);
  const Cell cell = default_cell();
  const RobotPlan plan = plan_robot(run.part, run.view, run.tour, cell, kClosed);
  ASSERT_EQ(plan.viewpoints.size(), 24u);
  ASSERT_EQ(plan.setups.size(), 1u);
  const std::vector<TimedMove>& moves = plan.setups.front().moves;
  const Eigen::Isometry3d& part_pose = plan.setups.front().part_pose;
  EXPECT_EQ(plan.reachable + plan.corrected + plan.unrecoverable, 24);
  EXPECT_GT(plan.reachable + plan.corrected, 12);  // a small ball in front of the arm
  EXPECT_EQ(static_cast<std::int64_t>(plan.order.size()), plan.reachable + plan.corrected);
  // A collision world of its own, to re-check independently of the planner.
  const PlacedPart placed = place_part(run.part, cell);
  EXPECT_TRUE(placed.part_pose.isApprox(part_pose));
  EXPECT_EQ(placed.cell.obstacles.size(), cell.obstacles.size() + 1);  // the holder
  const CollisionChecker checker(placed.cell, placed.part_in_base, kClosed);
  expect_dense_free(moves, cell, checker);
  // Starts and ends at home; the dwell configuration reaches the planned pose.
  EXPECT_NEAR((moves.front().from - cell.home).norm(), 0.0, 1e-12);
  EXPECT_NEAR((moves.back().to - cell.home).norm(), 0.0, 1e-12);
  int dwells = 0;
  for (const TimedMove& m : moves) {
    if (m.viewpoint < 0) continue;
    ++dwells;
    const RobotViewpoint& r = plan.viewpoints[m.viewpoint];
    ASSERT_NE(r.status, RobotStatus::kUnrecoverable);
    const JointState s = sample(moves, m.start_s + 0.5 * m.duration_s);
    EXPECT_NEAR((s.position - r.configuration).norm(), 0.0, 1e-12);
    EXPECT_NEAR(s.velocity.norm(), 0.0, 1e-12);
    const Eigen::Isometry3d tcp = forward_kinematics(cell.robot, s.position) * Eigen::Translation3d(0, 0, cell.tool.length_m);
    EXPECT_NEAR((tcp.translation() - part_pose * r.chosen_position).norm(), 0.0, 1e-6);
    EXPECT_NEAR((tcp.linear().col(2) - part_pose.linear() * r.chosen_direction).norm(), 0.0, 1e-6);
    EXPECT_LE(r.ray_angle_rad, RobotOptions{}.theta_r_rad + 1e-12);
    EXPECT_EQ(r.setup, 0);
    const Viewpoint& v = run.view.viewpoints[m.viewpoint];
    EXPECT_NEAR((r.chosen_position - v.surface_point).norm(), 0.05, 1e-9);  // r_s from the generator
  }
  EXPECT_EQ(dwells, static_cast<int>(plan.order.size()));
  // Speed and acceleration limits hold along the whole timed trajectory.
  const double end = moves.back().start_s + moves.back().duration_s;
  for (double t = 0.0; t <= end; t += 0.001) {
    const JointState s = sample(moves, t);
    for (int j = 0; j < 6; ++j) {
      ASSERT_LE(std::abs(s.velocity[j]), cell.robot.max_velocity[j] * cell.speed_scale * (1 + 1e-9)) << t;
      ASSERT_LE(std::abs(s.acceleration[j]), cell.robot.max_acceleration[j] * cell.speed_scale * (1 + 1e-9)) << t;
    }
  }
  EXPECT_NEAR(end, plan.execution_s, 1e-9);
  EXPECT_GT(plan.execution_s, dwells * cell.dwell_s);
  EXPECT_GT(plan.collision_checks, 0);
  // Ordered by joint time: no worse than the tour's order, no better than the bound;
  // the round nozzle's roll held, so joint 6 never moves.
  EXPECT_TRUE(plan.ordered_by_joint_time);
  EXPECT_LE(plan.dp_cost_s, plan.tour_order_cost_s + 1e-9);
  EXPECT_GE(plan.dp_cost_s, plan.lower_bound_s - 1e-9);
  EXPECT_GT(plan.lower_bound_s, 0.0);
  for (const TimedMove& m : moves) {
    EXPECT_EQ(m.from[5], cell.home[5]);
    EXPECT_EQ(m.to[5], cell.home[5]);
  }
}

// With dwell_s 0 the program is one time-optimal path per setup that passes
// every viewpoint without stopping, exactly (1e-6 m at the TCP) at the time
// its zero dwell marks; quicker than stopping at each, inside every limit at
// 1 ms, free under the dense re-check, and the same bytes each run.
TEST(RobotPlan, WithNoDwellTheNozzlePassesEveryViewpointWithoutStopping) {
  const SmallRun run = small_run(0.03, 24);
  Cell cell = default_cell();
  cell.dwell_s = 0.0;
  const RobotPlan plan = plan_robot(run.part, run.view, run.tour, cell, kClosed);
  ASSERT_EQ(plan.setups.size(), 1u);
  const SetupPlan& sp = plan.setups.front();
  const std::vector<TimedMove>& moves = sp.moves;
  ASSERT_GT(sp.order.size(), 12u);
  EXPECT_GT(sp.blended_corners, static_cast<std::int32_t>(sp.order.size()) / 2);
  EXPECT_LT(sp.execution_s, 0.95 * sp.rest_to_rest_s);
  const PlacedPart placed = place_part(run.part, cell);
  const CollisionChecker checker(placed.cell, placed.part_in_base, kClosed);
  expect_dense_free(moves, cell, checker);
  int passes = 0, moving = 0;
  for (const TimedMove& m : moves) {
    if (m.viewpoint < 0) continue;
    ++passes;
    EXPECT_EQ(m.duration_s, 0.0);
    const RobotViewpoint& r = plan.viewpoints[m.viewpoint];
    const JointState s = sample(moves, m.start_s);
    EXPECT_LE((s.position - r.configuration).norm(), 1e-9);
    const Eigen::Isometry3d tcp = forward_kinematics(cell.robot, s.position) * Eigen::Translation3d(0, 0, cell.tool.length_m);
    EXPECT_NEAR((tcp.translation() - sp.part_pose * r.chosen_position).norm(), 0.0, 1e-6);
    EXPECT_NEAR((tcp.linear().col(2) - sp.part_pose.linear() * r.chosen_direction).norm(), 0.0, 1e-6);
    moving += s.velocity.norm() > 1e-3;
  }
  EXPECT_EQ(passes, static_cast<int>(sp.order.size()));
  EXPECT_GT(moving, passes / 2) << "most viewpoints are passed on the move";
  for (double t = 0.0; t <= sp.execution_s; t += 0.001) {
    const JointState s = sample(moves, t);
    for (int j = 0; j < 6; ++j) {
      ASSERT_LE(std::abs(s.velocity[j]), cell.robot.max_velocity[j] * cell.speed_scale * (1 + 1e-9)) << t;
      ASSERT_LE(std::abs(s.acceleration[j]), cell.robot.max_acceleration[j] * cell.speed_scale * (1 + 1e-9)) << t;
    }
  }
  EXPECT_NEAR((sample(moves, sp.execution_s).position - cell.home).norm(), 0.0, 1e-9);
  // The published points: increasing times, and the same for a second run.
  const std::vector<double> times = sample_times(moves, kTrajectoryPointGapS);
  EXPECT_TRUE(std::is_sorted(times.begin(), times.end()));
  const RobotPlan again = plan_robot(run.part, run.view, run.tour, cell, kClosed);
  const std::vector<double> times_again = sample_times(again.setups.front().moves, kTrajectoryPointGapS);
  ASSERT_EQ(times, times_again);
  for (const double t : times) {
    ASSERT_EQ(sample(moves, t).position, sample(again.setups.front().moves, t).position);
  }
  // Rest to rest (blend_rad 0) is the same legs, stopping at every waypoint.
  RobotOptions rest = kClosed;
  rest.blend_rad = 0.0;
  const RobotPlan stops = plan_robot(run.part, run.view, run.tour, cell, rest);
  EXPECT_NEAR(stops.execution_s, sp.rest_to_rest_s, 1e-9);
  EXPECT_EQ(stops.setups.front().blended_corners, 0);
}

TEST(RobotPlan, APartTheArmCannotClearIsRefusedUpFront) {
  const TriMesh huge = test::make_icosphere(2, 0.6);  // 1.2 m across, through the arm
  try {
    check_cell(huge, default_cell(), kClosed);
    ADD_FAILURE() << "accepted";
  } catch (const CellError& e) {
    EXPECT_NE(std::string(e.what()).find("home"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--units"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(check_cell(test::make_icosphere(2, 0.03), default_cell(), kClosed));
}

// A part larger across than the arm reaches is warned about, with what to
// do; the Bunny (0.25 m across) is not.
TEST(RobotPlan, APartLargerThanTheArmReachesIsWarnedAbout) {
  const Cell cell = default_cell();  // the UR3e: 0.457 + 0.092 + the 0.15 m nozzle
  const std::string big = arm_reach_warning(test::make_icosphere(1, 0.3), cell);
  EXPECT_NE(big.find("ur3e"), std::string::npos) << big;
  EXPECT_NE(big.find("--units"), std::string::npos) << big;
  EXPECT_NE(big.find("ur10e"), std::string::npos) << big;
  EXPECT_TRUE(arm_reach_warning(test::make_icosphere(1, 0.1), cell).empty());
  Cell large = cell;
  large.robot = ur_model("ur10e");
  EXPECT_TRUE(arm_reach_warning(test::make_icosphere(1, 0.3), large).empty());
}

// A home where the arm folds onto itself, or reaches into an obstacle, is
// named as such, not blamed on the part.
TEST(RobotPlan, AHomeThatCollidesWithTheArmOrAnObstacleSaysSo) {
  const TriMesh small = test::make_icosphere(2, 0.03);
  auto error_of = [&](const Cell& cell) {
    try {
      check_cell(small, cell, kClosed);
    } catch (const CellError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  Cell folded = default_cell();
  folded.home[2] = 3.0;  // the elbow bent back on itself
  const std::string self = error_of(folded);
  EXPECT_NE(self.find("its own links touch"), std::string::npos) << self;
  EXPECT_EQ(self.find("part"), std::string::npos) << self;
  Cell boxed = default_cell();
  box_at_wrist(boxed, boxed.home);
  const std::string box = error_of(boxed);
  EXPECT_NE(box.find("clear of 'box'"), std::string::npos) << box;
}

TEST(RobotPlan, OutOfReachViewpointsAreUnrecoverableNotACrash) {
  const SmallRun run = small_run(0.03, 12);
  Cell cell = default_cell();
  cell.part_position_m = Eigen::Vector3d(-1.5, 0.0, 0.1);  // behind the arm, far beyond its reach
  const RobotPlan plan = plan_robot(run.part, run.view, run.tour, cell, kClosed);
  EXPECT_EQ(plan.unrecoverable, 12);
  EXPECT_TRUE(plan.order.empty());
  for (const RobotViewpoint& r : plan.viewpoints) EXPECT_NE(r.reason.find("reach"), std::string::npos) << r.reason;
  EXPECT_FALSE(plan.warnings.empty());
}

// The nozzle pointing down at two spots 10 cm up and 20 cm apart, a 15 cm
// wall between them: the straight move drags the tip through the wall (it
// rises to 13 cm on the way); backing the tool off 8 cm along its own axis
// (up, away from what it points at) clears it.
TEST(RobotPlan, TheRetractDetourBacksTheToolOffAlongItsAxis) {
  Cell cell = bare_cell();
  const TriMesh away = far_away_part();
  Obstacle wall;
  wall.name = "wall";
  wall.size = Eigen::Vector3d(0.01, 0.30, 0.15);
  wall.pose.translation() = Eigen::Vector3d(0.25, 0.10, 0.075);
  cell.obstacles.push_back(wall);
  const CollisionChecker checker(cell, away, kOpen);
  // The configuration closest to home whose tip is at `tip`, jet straight down.
  auto pointing_down_at = [&](const Eigen::Vector3d& tip) {
    Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
    tcp.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // z down
    tcp.translation() = tip;
    std::optional<Joints> best;
    for (const Joints& q : inverse_kinematics(cell.robot, tcp * Eigen::Translation3d(0, 0, -cell.tool.length_m))) {
      for (const Joints& e : limit_equivalents(cell.robot, q)) {
        if (!checker.in_collision(e) && (!best || (e - cell.home).norm() < (*best - cell.home).norm())) best = e;
      }
    }
    return best;
  };
  const std::optional<Joints> a = pointing_down_at({0.15, 0.10, 0.10}), b = pointing_down_at({0.35, 0.10, 0.10});
  ASSERT_TRUE(a && b);
  ASSERT_FALSE(checker.motion_free(*a, *b)) << "the wall should block the straight move";
  const Transition t = plan_transition(checker, cell, kOpen, *a, *b);
  ASSERT_TRUE(t.found);
  EXPECT_FALSE(t.searched) << "the retract detour should do without a search";
  ASSERT_EQ(t.waypoints.size(), 4u);  // a, a backed off, b backed off, b
  for (const auto& [end, next] : {std::pair{*a, t.waypoints[1]}, std::pair{*b, t.waypoints[2]}}) {
    const Eigen::Isometry3d from = forward_kinematics(cell.robot, end), to = forward_kinematics(cell.robot, next);
    // Backed off along the tool axis by one of the retract distances (3 cm clears the wall here).
    const double back = (from.translation() - to.translation()).dot(from.linear().col(2));
    EXPECT_TRUE(std::abs(back - 0.03) < 1e-9 || std::abs(back - 0.08) < 1e-9) << back;
    EXPECT_NEAR((to.translation() - (from.translation() - back * from.linear().col(2))).norm(), 0.0, 1e-9);
    EXPECT_GT(to.translation().z(), from.translation().z() + 0.029);  // up, away from the spot below
    EXPECT_NEAR((to.linear() - from.linear()).norm(), 0.0, 1e-9);
  }
  for (std::size_t k = 1; k < t.waypoints.size(); ++k) EXPECT_TRUE(checker.motion_free(t.waypoints[k - 1], t.waypoints[k]));
}

// A viewpoint whose chosen configuration no leg reaches (here: it is in
// collision) is reached in another of its valid configurations, and the
// legs say which; with no other, it is dropped.
TEST(RobotPlan, ALegThatCannotReachTheChosenConfigurationTakesAnotherOne) {
  Cell cell = bare_cell();
  const TriMesh away = far_away_part();
  Joints blocked = cell.home, other = cell.home, first = cell.home;
  blocked[0] += 1.0;
  other[0] -= 1.0;
  first[1] += 0.2;
  box_at_wrist(cell, blocked);
  const CollisionChecker checker(cell, away, kOpen);
  ASSERT_TRUE(checker.in_collision(blocked));
  ASSERT_FALSE(checker.in_collision(other)) << checker.explain(other);
  ASSERT_FALSE(checker.in_collision(first)) << checker.explain(first);
  detail::Sequence seq;
  seq.order = {0, 1};
  seq.configs = {first, blocked};
  seq.thetas = {0.0, 0.0};
  std::vector<std::vector<detail::Node>> nodes(2);
  nodes[0] = {{first, 0.0}};
  nodes[1] = {{blocked, 0.0}, {other, 0.5}};
  const detail::Legs legs = detail::connect_legs(checker, cell, kOpen, seq, nodes, {});
  ASSERT_EQ(legs.order, (std::vector<std::int32_t>{0, 1}));
  EXPECT_TRUE(legs.dropped.empty());
  ASSERT_EQ(legs.node, (std::vector<std::int32_t>{-1, 1}));
  EXPECT_NEAR((legs.configs[1] - other).norm(), 0.0, 1e-12);
  EXPECT_EQ(legs.counts.other_configuration, 1);
  EXPECT_EQ(legs.counts.failed, 0);
  EXPECT_TRUE(legs.back_home);
  ASSERT_EQ(legs.waypoints.size(), 3u);  // home → first → other → home
  EXPECT_NEAR((legs.waypoints[1].back() - other).norm(), 0.0, 1e-12);
  for (const auto& leg : legs.waypoints)
    for (std::size_t k = 1; k < leg.size(); ++k) EXPECT_TRUE(checker.motion_free(leg[k - 1], leg[k]));

  nodes[1] = {{blocked, 0.0}};
  const detail::Legs dropped = detail::connect_legs(checker, cell, kOpen, seq, nodes, {});
  EXPECT_EQ(dropped.order, (std::vector<std::int32_t>{0}));
  EXPECT_EQ(dropped.dropped, (std::vector<std::int32_t>{1}));
  EXPECT_EQ(dropped.counts.other_configuration, 0);
  EXPECT_EQ(dropped.counts.failed, 1);
}

// A viewpoint none of whose six configurations nearest the arm is free is
// dropped where the sequence put it, and then placed elsewhere in the
// program in a free configuration farther away (between home and the first
// viewpoint, where it costs no detour); another setup's program that reaches
// it takes it the same way.
TEST(RobotPlan, AViewpointDroppedOnTheWayIsPlacedElsewhereInTheProgram) {
  Cell cell = bare_cell();
  const TriMesh away = far_away_part();
  auto swung = [&](double base, double spin) {
    Joints q = cell.home;
    q[0] += base;
    q[5] += spin;
    return q;
  };
  const Joints a = swung(0.8, 0.0), c = swung(0.3, 0.0), free_one = swung(-0.1, 0.0);
  Cell open_cell = cell;
  box_at_wrist(cell, swung(1.5, 0.0));  // around the wrist of every configuration swung to 1.5
  const CollisionChecker checker(cell, away, kOpen);
  std::vector<std::vector<detail::Node>> nodes(3);
  nodes[0] = {{a, 0.0}};
  for (int k = 0; k < 7; ++k) nodes[1].push_back({swung(1.5, 0.1 * k), 0.1 * k});  // all in the box
  nodes[1].push_back({free_one, 1.0});
  nodes[2] = {{c, 0.0}};
  for (const auto& n : nodes[1]) ASSERT_EQ(checker.in_collision(n.q), &n != &nodes[1].back());
  ASSERT_FALSE(checker.in_collision(a) || checker.in_collision(c)) << checker.explain(a) << checker.explain(c);
  detail::Sequence seq;
  seq.order = {0, 1, 2};
  seq.configs = {a, nodes[1][0].q, c};
  seq.thetas = {0.0, 0.0, 0.0};
  const detail::Legs legs = detail::connect_legs(checker, cell, kOpen, seq, nodes, {});
  EXPECT_TRUE(legs.dropped.empty());
  EXPECT_EQ(legs.counts.reinserted, 1);
  EXPECT_EQ(legs.counts.failed, 0);
  EXPECT_EQ(legs.counts.other_configuration, 0);
  ASSERT_EQ(legs.order, (std::vector<std::int32_t>{1, 0, 2}));
  EXPECT_EQ(legs.node[0], 7);
  EXPECT_NEAR((legs.configs[0] - free_one).norm(), 0.0, 1e-12);
  ASSERT_EQ(legs.waypoints.size(), 4u);  // home → 1 → 0 → 2 → home
  EXPECT_EQ(legs.counts.straight + legs.counts.planned, 4);
  for (std::size_t k = 0; k < legs.waypoints.size(); ++k) {
    const auto& leg = legs.waypoints[k];
    EXPECT_NEAR((leg.front() - (k == 0 ? cell.home : legs.configs[k - 1])).norm(), 0.0, 1e-12);
    EXPECT_NEAR((leg.back() - (k < legs.order.size() ? legs.configs[k] : cell.home)).norm(), 0.0, 1e-12);
    for (std::size_t j = 1; j < leg.size(); ++j) EXPECT_TRUE(checker.motion_free(leg[j - 1], leg[j]));
  }

  // Only its blocked configurations: it stays dropped; then a program of
  // another setup, where nothing is in the way, takes it.
  nodes[1].pop_back();
  detail::Legs dropped = detail::connect_legs(checker, cell, kOpen, seq, nodes, {});
  ASSERT_EQ(dropped.dropped, (std::vector<std::int32_t>{1}));
  EXPECT_EQ(dropped.counts.failed, 1);
  EXPECT_EQ(dropped.counts.reinserted, 0);
  const CollisionChecker other(open_cell, away, kOpen);
  std::vector<std::vector<detail::Node>> there(3);
  there[1] = nodes[1];
  EXPECT_TRUE(detail::insert_viewpoints(other, open_cell, there, {1}, dropped).empty());
  EXPECT_EQ(dropped.order.size(), 3u);
  EXPECT_NE(std::find(dropped.order.begin(), dropped.order.end(), 1), dropped.order.end());
  EXPECT_EQ(dropped.waypoints.size(), 4u);
  EXPECT_TRUE(detail::insert_viewpoints(checker, cell, nodes, {1}, dropped) == std::vector<std::int32_t>{1})
      << "in the boxed cell, nothing joins it";
}

// A viewpoint behind a box that every quick transition runs into (straight,
// backed off along the tool, by way of home) is placed only by the searched
// insertion, whose legs pass the recheck, and only while its budget lasts.
TEST(RobotPlan, AViewpointNoQuickTransitionReachesIsPlacedBySearching) {
  Cell cell = bare_cell();
  const TriMesh away = far_away_part();
  Joints target = cell.home, mid = cell.home;
  target[0] += 2.0;
  mid[0] += 1.0;
  box_at_wrist(cell, mid);
  cell.obstacles.back().size = Eigen::Vector3d(0.12, 0.12, 0.12);
  const CollisionChecker checker(cell, away, kOpen);
  ASSERT_FALSE(checker.in_collision(cell.home)) << checker.explain(cell.home);
  ASSERT_FALSE(checker.in_collision(target)) << checker.explain(target);
  std::vector<std::vector<detail::Node>> nodes(1);
  nodes[0] = {{target, 0.0}};
  detail::Legs empty;  // home → home
  empty.waypoints = {{cell.home, cell.home}};
  empty.counts.straight = 1;

  detail::Legs quick = empty;
  ASSERT_EQ(detail::insert_viewpoints(checker, cell, nodes, {0}, quick), std::vector<std::int32_t>{0})
      << "a quick transition passes the box: the test needs a bigger one";
  EXPECT_EQ(quick.counts.searched, 0);

  int none = 1;  // too little for the two legs of a try
  detail::Legs starved = empty;
  const detail::InsertionSearch no_budget{kOpen, 1, none};
  EXPECT_EQ(detail::insert_viewpoints(checker, cell, nodes, {0}, starved, &no_budget), std::vector<std::int32_t>{0});
  EXPECT_EQ(none, 1);
  EXPECT_EQ(starved.counts.searched, 0);

  int budget = 10;
  detail::Legs searched = empty;
  const detail::InsertionSearch search{kOpen, 1, budget};
  ASSERT_TRUE(detail::insert_viewpoints(checker, cell, nodes, {0}, searched, &search).empty());
  EXPECT_GT(searched.counts.searched, 0);
  EXPECT_EQ(budget, 10 - searched.counts.searched);
  ASSERT_EQ(searched.order, std::vector<std::int32_t>{0});
  ASSERT_EQ(searched.waypoints.size(), 2u);  // home → it → home
  EXPECT_EQ(searched.counts.straight + searched.counts.planned, 2);
  EXPECT_EQ(searched.counts.planned, 2);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& leg = searched.waypoints[k];
    EXPECT_NEAR((leg.front() - (k == 0 ? cell.home : target)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((leg.back() - (k == 0 ? target : cell.home)).norm(), 0.0, 1e-12);
    ASSERT_GE(leg.size(), 3u);
    std::vector<TimedMove> moves;
    double at = 0.0;
    for (std::size_t j = 1; j < leg.size(); ++j) {
      moves.push_back(time_move(leg[j - 1], leg[j], cell.robot.max_velocity, cell.robot.max_acceleration, at));
      at += moves.back().duration_s;
    }
    expect_dense_free(moves, cell, checker);
  }
}

TEST(RobotPlan, AnObstacleInTheWayForcesADetourThatPassesTheRecheck) {
  Cell cell = bare_cell();
  const TriMesh away = far_away_part();
  const Joints a = cell.home;
  Joints b = a;
  b[0] += 2.0;  // swing the base
  Joints mid = a;
  mid[0] += 1.0;
  box_at_wrist(cell, mid);  // where the wrist passes half way: the straight move is blocked
  const CollisionChecker checker(cell, away, kOpen);
  ASSERT_FALSE(checker.in_collision(a)) << checker.explain(a);
  ASSERT_FALSE(checker.in_collision(b)) << checker.explain(b);
  ASSERT_TRUE(checker.in_collision(mid));
  EXPECT_FALSE(checker.motion_free(a, b));
  const Transition t = plan_transition(checker, cell, kOpen, a, b);
  ASSERT_TRUE(t.found);
  EXPECT_TRUE(t.planned);
  ASSERT_GE(t.waypoints.size(), 3u);
  EXPECT_NEAR((t.waypoints.front() - a).norm(), 0.0, 1e-12);
  EXPECT_NEAR((t.waypoints.back() - b).norm(), 0.0, 1e-12);
  auto recheck = [&](const Transition& tr) {
    std::vector<TimedMove> moves;
    double at = 0.0;
    for (std::size_t k = 1; k < tr.waypoints.size(); ++k) {
      moves.push_back(time_move(tr.waypoints[k - 1], tr.waypoints[k], cell.robot.max_velocity,
                                cell.robot.max_acceleration, at));
      at += moves.back().duration_s;
    }
    expect_dense_free(moves, cell, checker);
  };
  recheck(t);
  // OMPL itself, on the same blocked move: found, reproducible for a seed,
  // and clear when re-checked 10× finer.
  const Transition searched = searched_transition(checker, cell, kOpen, a, b, 11);
  ASSERT_TRUE(searched.found);
  EXPECT_TRUE(searched.searched);
  ASSERT_GE(searched.waypoints.size(), 3u);
  EXPECT_NEAR((searched.waypoints.front() - a).norm(), 0.0, 1e-12);
  EXPECT_NEAR((searched.waypoints.back() - b).norm(), 0.0, 1e-12);
  recheck(searched);
  const Transition again = searched_transition(checker, cell, kOpen, a, b, 11);
  ASSERT_EQ(again.waypoints.size(), searched.waypoints.size());
  for (std::size_t k = 0; k < again.waypoints.size(); ++k) EXPECT_EQ(again.waypoints[k], searched.waypoints[k]);
}

// A blend that would cut into an obstacle is made sharp. An L in joint
// space (the base turns, then the elbow), and a pebble where the wide blend
// of its corner puts the nozzle, clear of the L's own legs. However far the
// corner may be cut, the timed motion stays free under the dense re-check
// and is never slower than stopping; the wide blend keeps the corner sharp,
// a narrow one that misses the pebble blends it.
TEST(RobotPlan, ABlendThatCollidesIsKeptSharp) {
  Cell cell = bare_cell();
  const TriMesh away = far_away_part();
  const Joints a = cell.home;
  Joints corner = a;
  corner[0] += 2.0;
  Joints b = corner;
  b[2] -= 1.4;
  const std::vector<Joints> via{a, corner, b};
  const BlendedPath wide(via, 0.6);
  const Joints cut = wide.position(wide.waypoint_s(1));
  ASSERT_GT((cut - corner).norm(), 0.25);
  auto clear = [&](const CollisionChecker& c) { return c.motion_free(a, corner) && c.motion_free(corner, b); };
  ASSERT_TRUE(clear(CollisionChecker(cell, away, kOpen)));
  Obstacle pebble;
  pebble.name = "pebble";
  pebble.size = Eigen::Vector3d::Constant(0.01);
  pebble.pose.translation() = forward_kinematics(cell.robot, cut) * Eigen::Vector3d(0, 0, cell.tool.length_m - 0.005);
  cell.obstacles.push_back(pebble);
  const CollisionChecker checker(cell, away, kOpen);
  ASSERT_TRUE(checker.in_collision(cut)) << checker.explain(cut);
  ASSERT_TRUE(clear(checker));
  cell.dwell_s = 0.5;
  for (const double blend : {0.02, 0.6}) {
    RobotOptions options = kOpen;
    options.blend_rad = blend;
    const detail::TimedProgram timed = detail::time_blended(checker, cell, options, {via}, {});
    EXPECT_LE(timed.moves.back().start_s + timed.moves.back().duration_s, timed.rest_to_rest_s + 1e-12) << blend;
    expect_dense_free(timed.moves, cell, checker);
    EXPECT_NEAR((sample(timed.moves, 0.0).position - a).norm(), 0.0, 1e-12);
    EXPECT_NEAR((timed.moves.back().to - b).norm(), 0.0, 1e-9);
    EXPECT_EQ(timed.kept_sharp, blend > 0.1 ? 1 : 0) << blend;
    EXPECT_EQ(timed.blended, blend > 0.1 ? 0 : 1) << blend;
  }
}

// The searched path's shortcut is the quickest by time: on the path through
// the box above with every segment split in three, it matches the best of
// every subsequence of waypoints whose jumps are free, by exhaustion.
TEST(RobotPlan, TheSearchedPathsShortcutIsTheQuickestByTime) {
  Cell cell = bare_cell();
  const TriMesh away = far_away_part();
  const Joints a = cell.home;
  Joints b = a, mid = a;
  b[0] += 2.0;
  mid[0] += 1.0;
  box_at_wrist(cell, mid);
  const CollisionChecker checker(cell, away, kOpen);
  const Transition searched = searched_transition(checker, cell, kOpen, a, b, 11);
  ASSERT_TRUE(searched.found);
  std::vector<Joints> path{searched.waypoints.front()};
  for (std::size_t k = 1; k < searched.waypoints.size(); ++k) {
    for (const double f : {1.0 / 3.0, 2.0 / 3.0, 1.0}) {
      path.push_back(searched.waypoints[k - 1] + f * (searched.waypoints[k] - searched.waypoints[k - 1]));
    }
  }
  ASSERT_LE(path.size(), 16u);
  const Joints& v = cell.robot.max_velocity;
  const Joints& acc = cell.robot.max_acceleration;
  auto seconds = [&](const std::vector<Joints>& w) {
    double t = 0.0;
    for (std::size_t k = 1; k < w.size(); ++k) t += time_move(w[k - 1], w[k], v, acc, 0.0).duration_s;
    return t;
  };
  const std::vector<Joints> quick = detail::quickest_shortcut(checker, path, v, acc);
  EXPECT_EQ(quick.front(), path.front());
  EXPECT_EQ(quick.back(), path.back());
  for (std::size_t k = 1; k < quick.size(); ++k) EXPECT_TRUE(checker.motion_free(quick[k - 1], quick[k]));
  EXPECT_LE(seconds(quick), seconds(searched.waypoints) + 1e-12);
  // Every subsequence, its jumps free (pairs checked once).
  const std::size_t n = path.size();
  std::vector<std::vector<char>> free(n, std::vector<char>(n, 0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) free[i][j] = j == i + 1 || checker.motion_free(path[i], path[j]);
  double best = 1e300;
  for (std::uint32_t mask = 0; mask < (1u << (n - 2)); ++mask) {
    std::vector<std::size_t> keep{0};
    for (std::size_t k = 1; k + 1 < n; ++k)
      if (mask & (1u << (k - 1))) keep.push_back(k);
    keep.push_back(n - 1);
    double t = 0.0;
    bool ok = true;
    for (std::size_t k = 1; k < keep.size() && ok; ++k) {
      ok = free[keep[k - 1]][keep[k]];
      t += time_move(path[keep[k - 1]], path[keep[k]], v, acc, 0.0).duration_s;
    }
    if (ok) best = std::min(best, t);
  }
  EXPECT_NEAR(seconds(quick), best, 1e-12);
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

// Every assignment and every rotation, by brute force, on small random graphs.
TEST(LayeredGraph, DynamicProgrammingMatchesExhaustiveSearch) {
  std::mt19937_64 rng(13);
  std::uniform_int_distribution<int> size(1, 3);
  std::uniform_real_distribution<double> cost(0.1, 5.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 5;
    detail::LayeredGraph g;
    for (int k = 0; k < n; ++k) g.sizes.push_back(size(rng));
    for (int k = 0; k < n; ++k) {
      g.home.emplace_back();
      for (int a = 0; a < g.sizes[k]; ++a) g.home.back().push_back(cost(rng));
      g.step.emplace_back();
      for (int a = 0; a < g.sizes[k] * g.sizes[(k + 1) % n]; ++a) g.step.back().push_back(cost(rng));
    }
    auto step = [&](int k, int a, int b) { return g.step[k][a * g.sizes[(k + 1) % n] + b]; };
    double best_path = 1e300, best_cycle = 1e300;
    std::vector<int> choice(n, 0);
    for (;;) {
      // Open path home → 0 → … → n-1 → home.
      double p = g.home[0][choice[0]] + g.home[n - 1][choice[n - 1]];
      for (int k = 0; k + 1 < n; ++k) p += step(k, choice[k], choice[k + 1]);
      best_path = std::min(best_path, p);
      // Closed tour with home between layers s-1 and s.
      for (int s = 0; s < n; ++s) {
        double c = g.home[s][choice[s]] + g.home[(s + n - 1) % n][choice[(s + n - 1) % n]];
        for (int i = 0; i + 1 < n; ++i) {
          const int k = (s + i) % n;
          c += step(k, choice[k], choice[(k + 1) % n]);
        }
        best_cycle = std::min(best_cycle, c);
      }
      int k = 0;
      while (k < n && ++choice[k] == g.sizes[k]) choice[k++] = 0;
      if (k == n) break;
    }
    const detail::Route path = detail::best_path(g), cycle = detail::best_cycle(g);
    EXPECT_NEAR(path.cost, best_path, 1e-12) << "trial " << trial;
    EXPECT_NEAR(cycle.cost, best_cycle, 1e-12) << "trial " << trial;
    // The route's own nodes and start give back its cost.
    double c = g.home[cycle.first_layer][cycle.node[cycle.first_layer]];
    int k = cycle.first_layer;
    for (int i = 0; i + 1 < n; ++i, k = (k + 1) % n) c += step(k, cycle.node[k], cycle.node[(k + 1) % n]);
    c += g.home[k][cycle.node[k]];
    EXPECT_NEAR(c, cycle.cost, 1e-12) << "trial " << trial;
  }
}

}  // namespace
}  // namespace coverpath
