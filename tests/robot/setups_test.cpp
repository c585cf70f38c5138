// Several setups of the part: resting poses against hand answers, the
// choice of the fewest setups, and whole plans whose far side only a second
// setup reaches.
#include "coverpath/core/exceptions.h"
#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/robot/robot_io.h"
#include "coverpath/robot/robot_plan.h"
#include "coverpath/robot/setups.h"
#include "robot/detail/convex_hull.h"
#include "support/fixtures.h"
#include "support/small_run.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>

namespace coverpath {
namespace {

TriMesh scaled(const TriMesh& mesh, const Eigen::Vector3d& scale) {
  Vertices v = mesh.vertices();
  for (Eigen::Index i = 0; i < v.rows(); ++i) v.row(i) = v.row(i).cwiseProduct(scale.transpose());
  return TriMesh(v, mesh.faces());
}

// A closed cylinder about z: n sides, radius r, height h, caps fanned from their centres.
TriMesh make_cylinder(int n, double r, double h) {
  Vertices v(2 * n + 2, 3);
  Faces f(4 * n, 3);
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * k / n;
    v.row(k) << r * std::cos(a), r * std::sin(a), 0.0;
    v.row(n + k) << r * std::cos(a), r * std::sin(a), h;
  }
  v.row(2 * n) << 0, 0, 0;
  v.row(2 * n + 1) << 0, 0, h;
  for (int k = 0; k < n; ++k) {
    const int k1 = (k + 1) % n;
    f.row(4 * k) << k, k1, n + k1;
    f.row(4 * k + 1) << k, n + k1, n + k;
    f.row(4 * k + 2) << 2 * n, k1, k;
    f.row(4 * k + 3) << 2 * n + 1, n + k, n + k1;
  }
  return TriMesh(v, f);
}

void expect_rests_on(const RestingPose& pose, const Eigen::Vector3d& normal, double tipping_rad) {
  EXPECT_NEAR((pose.down_normal - normal.normalized()).norm(), 0.0, 1e-9) << pose.down_normal.transpose();
  EXPECT_NEAR(pose.tipping_angle_rad, tipping_rad, 1e-9);
  EXPECT_NEAR((pose.rotation * pose.down_normal + Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(pose.rotation.determinant(), 1.0, 1e-12);
}

// Our quickhull against CGAL's convex_hull_3 (the oracle; GPL, so only in
// the tests): the same volume, every point inside or on it, a closed surface
// of outward triangles whose corners are input points.
void expect_hull_as_cgal(const std::vector<Eigen::Vector3d>& points, const char* what) {
  SCOPED_TRACE(what);
  const auto triangles = detail::convex_hull_triangles(points);
  ASSERT_GE(triangles.size(), 4u);
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::vector<Kernel::Point_3> input;
  for (const Eigen::Vector3d& p : points) input.emplace_back(p.x(), p.y(), p.z());
  CGAL::Surface_mesh<Kernel::Point_3> oracle;
  CGAL::convex_hull_3(input.begin(), input.end(), oracle);
  const Eigen::Vector3d o = points.front();
  double volume = 0.0, oracle_volume = 0.0;
  for (const auto& t : triangles) volume += (t[0] - o).dot((t[1] - o).cross(t[2] - o)) / 6.0;
  for (const auto f : oracle.faces()) {
    std::vector<Eigen::Vector3d> c;
    for (const auto v : CGAL::vertices_around_face(oracle.halfedge(f), oracle)) {
      const auto& p = oracle.point(v);
      c.emplace_back(p.x(), p.y(), p.z());
    }
    oracle_volume += (c[0] - o).dot((c[1] - o).cross(c[2] - o)) / 6.0;
  }
  EXPECT_NEAR(volume, oracle_volume, 1e-9 * std::abs(oracle_volume));
  // Closed: every directed edge once, and its reverse once.
  std::map<std::pair<std::array<double, 3>, std::array<double, 3>>, int> edges;
  auto key = [](const Eigen::Vector3d& p) { return std::array<double, 3>{p.x(), p.y(), p.z()}; };
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) ++edges[{key(t[k]), key(t[(k + 1) % 3])}];
  for (const auto& [e, n] : edges) {
    EXPECT_EQ(n, 1);
    EXPECT_EQ(edges.count({e.second, e.first}), 1u);
  }
  const double scale = (triangles.front()[0] - o).norm() + 1.0;
  for (const auto& t : triangles) {
    const Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]);
    for (const Eigen::Vector3d& p : points) ASSERT_LE(n.dot(p - t[0]), 1e-12 * scale * n.norm());
    for (const Eigen::Vector3d& c : t) EXPECT_NE(std::find(points.begin(), points.end(), c), points.end());
  }
}

TEST(ConvexHull, MatchesCgalOnRandomBoxedAndRealPoints) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Vector3d> cloud;
  for (int k = 0; k < 3000; ++k) cloud.emplace_back(g(rng), g(rng), 0.3 * g(rng));
  expect_hull_as_cgal(cloud, "a Gaussian cloud");
  // A box's corners with points on its faces and edges (coplanar, collinear).
  std::uniform_int_distribution<int> cell(0, 4);
  std::vector<Eigen::Vector3d> box;
  for (int k = 0; k < 2000; ++k) {
    Eigen::Vector3d p(0.25 * cell(rng), 0.25 * cell(rng), 0.25 * cell(rng));
    p[k % 3] = (k / 3) % 2;  // on a face
    box.push_back(p);
  }
  for (int k = 0; k < 8; ++k) box.emplace_back(k & 1, (k >> 1) & 1, (k >> 2) & 1);
  expect_hull_as_cgal(box, "a box with points on its faces");
  const TriMesh sphere = test::make_icosphere(4, 0.05);
  std::vector<Eigen::Vector3d> on_sphere;
  for (std::int32_t v = 0; v < sphere.num_vertices(); ++v) on_sphere.push_back(sphere.vertex(v));
  expect_hull_as_cgal(on_sphere, "an icosphere's vertices (all on the hull)");
  const auto dir = test::catalogue_dir();
  if (dir.empty()) return;
  const TriMesh bunny = read_mesh(dir / "bun_zipper.ply").mesh;
  std::vector<Eigen::Vector3d> scan;
  for (std::int32_t f = 0; f < bunny.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) scan.push_back(bunny.vertex(bunny.faces()(f, k)));
  std::sort(scan.begin(), scan.end(), [](const auto& a, const auto& b) { return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3); });
  scan.erase(std::unique(scan.begin(), scan.end()), scan.end());
  expect_hull_as_cgal(scan, "the Bunny's vertices");
}

TEST(RestingPoses, ABoxRestsOnItsSixFacesTheBroadestMostStably) {
  // 1 x 2 x 3: on a 2 x 3 face the centre of mass is 0.5 up and 1 from the
  // nearest edge; on a 1 x 3 face, 1 up and 0.5; on a 1 x 2 face, 1.5 up and 0.5.
  const TriMesh box = scaled(test::make_cube(1.0), {1.0, 2.0, 3.0});
  const auto poses = resting_poses(box, true);
  ASSERT_EQ(poses.size(), 6u);
  const double x = std::atan2(1.0, 0.5), y = std::atan2(0.5, 1.0), z = std::atan2(0.5, 1.5);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(std::abs(poses[k].down_normal.x()), 1.0, 1e-12);
    expect_rests_on(poses[k], poses[k].down_normal, x);
    EXPECT_NEAR(std::abs(poses[2 + k].down_normal.y()), 1.0, 1e-12);
    expect_rests_on(poses[2 + k], poses[2 + k].down_normal, y);
    EXPECT_NEAR(std::abs(poses[4 + k].down_normal.z()), 1.0, 1e-12);
    expect_rests_on(poses[4 + k], poses[4 + k].down_normal, z);
    EXPECT_NEAR(poses[k].support_area_m2, 6.0, 1e-12);
  }
}

TEST(RestingPoses, ACylinderRestsOnItsCapsAndRollsOnItsSides) {
  // Radius 1, height 4, 24 sides: on a cap the centre of mass is 2 up and
  // cos(pi/24) from the nearest edge; on a side, cos(pi/24) up and sin(pi/24)
  // from the edges along it, so it tips (rolls) at pi/24.
  const int n = 24;
  const auto poses = resting_poses(make_cylinder(n, 1.0, 4.0), true);
  ASSERT_EQ(poses.size(), static_cast<std::size_t>(n + 2));
  const double cap = std::atan2(std::cos(M_PI / n), 2.0);
  expect_rests_on(poses[0], poses[0].down_normal, cap);
  expect_rests_on(poses[1], poses[1].down_normal, cap);
  EXPECT_NEAR(poses[0].down_normal.z() * poses[1].down_normal.z(), -1.0, 1e-12);
  for (int k = 2; k < n + 2; ++k) {
    EXPECT_NEAR(poses[k].down_normal.z(), 0.0, 1e-12);
    EXPECT_NEAR(poses[k].tipping_angle_rad, M_PI / n, 1e-9);
  }
}

TEST(RestingPoses, ATetrahedronRestsOnTheFacesItsCentreOfMassLiesOver) {
  // Corner tetrahedron (0,0,0), (4,0,0), (0,4,0), (0,0,1); centre of mass (1, 1, 0.25).
  Vertices v(4, 3);
  v << 0, 0, 0, 4, 0, 0, 0, 4, 0, 0, 0, 1;
  Faces f(4, 3);
  f << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  const TriMesh tet(v, f);
  EXPECT_NEAR((centre_of_mass(tet, true) - Eigen::Vector3d(1, 1, 0.25)).norm(), 0.0, 1e-12);
  const auto poses = resting_poses(tet, true);
  ASSERT_EQ(poses.size(), 4u);
  // The slanted face: 1/sqrt(18) below the centre of mass, whose foot lies
  // 1.0861577 from its nearest edge (by hand); the base: 0.25 below, 1 from
  // two edges; each upright side: 1 away, 0.25 from the base edge.
  expect_rests_on(poses[0], {1, 1, 4}, std::atan2(1.086157705902556, 1.0 / std::sqrt(18.0)));
  expect_rests_on(poses[1], {0, 0, -1}, std::atan(4.0));
  expect_rests_on(poses[2], poses[2].down_normal, std::atan(0.25));
  expect_rests_on(poses[3], poses[3].down_normal, std::atan(0.25));
  // A sliver whose apex leans far out: its base does not hold it.
  v.row(3) << 3, 3, 0.2;
  const auto leaning = resting_poses(TriMesh(v, f), true);
  for (const RestingPose& p : leaning) EXPECT_LT(p.down_normal.z(), 1.0 - 1e-9) << "rests on the base";
  EXPECT_LT(leaning.size(), 4u);
}

TEST(RestingPoses, AFlatPartHasNone) {
  EXPECT_TRUE(resting_poses(test::make_grid(4), false).empty());
}

TEST(ChooseSetups, FindsTheSmallestCoverWhereGreedyWouldTakeThree) {
  // A reaches 4 of 6, B and C three each but together all six.
  const double x = -1.0;
  const std::vector<std::vector<double>> angle = {
      {0.1, 0.1, 0.1, 0.1, x, x},
      {0.2, x, 0.2, x, 0.2, x},
      {x, 0.2, x, 0.2, x, 0.2},
  };
  EXPECT_EQ(choose_setups(angle, 3), (std::vector<std::int32_t>{1, 2}));
  // With room for one only, the one that reaches the most.
  EXPECT_EQ(choose_setups(angle, 1), (std::vector<std::int32_t>{0}));
  // Equal reach: the smaller summed correction wins, then the earlier.
  EXPECT_EQ(choose_setups({{0.3, 0.3}, {0.1, 0.1}, {0.1, 0.1}}, 2), (std::vector<std::int32_t>{1}));
  // Nothing reachable: the cell's own placement stays.
  EXPECT_EQ(choose_setups({{x, x}, {x, x}}, 2), (std::vector<std::int32_t>{0}));
}

TEST(Cell, ReadsSetupsAsAListOrAuto) {
  const test::TempDir dir;
  test::write_text(dir / "list.yaml",
                   "setups:\n  - {rpy: [0, 0, 0]}\n  - {rpy: [3.141592653589793, 0, 0], offset: [0, 0, 0.01], name: flipped}\n");
  const Cell list = read_cell(dir / "list.yaml");
  ASSERT_EQ(list.setups.size(), 2u);
  EXPECT_FALSE(list.setup_search.enabled);
  EXPECT_DOUBLE_EQ(list.setups[1].rpy_rad.x(), M_PI);
  EXPECT_DOUBLE_EQ(list.setups[1].offset_m.z(), 0.01);
  EXPECT_EQ(list.setups[1].label, "flipped");
  test::write_text(dir / "auto.yaml", "setups: auto\nsetup_search: {resting_poses: 3, turns: 2, max_setups: 2}\n");
  const Cell automatic = read_cell(dir / "auto.yaml");
  EXPECT_TRUE(automatic.setup_search.enabled);
  EXPECT_EQ(automatic.setup_search.resting_poses, 3);
  EXPECT_EQ(automatic.setup_search.turns, 2);
  EXPECT_EQ(automatic.setup_search.max_setups, 2);
  test::write_text(dir / "placed.yaml", "part: {position: auto}\nplacement: {radius: [0.2, 0.4], azimuth: [0, 1.5], radii: 3}\n");
  const Cell placed = read_cell(dir / "placed.yaml");
  EXPECT_TRUE(placed.placement.enabled);
  EXPECT_EQ(placed.placement.radius_m, Eigen::Vector2d(0.2, 0.4));
  EXPECT_EQ(placed.placement.azimuth_rad, Eigen::Vector2d(0.0, 1.5));
  EXPECT_EQ(placed.placement.radii, 3);
  for (const char* bad : {"part: {position: somewhere}\n", "placement: {radius: [0.4, 0.2]}\n",
                          "placement: {azimuth: [1, 0]}\n", "placement: {grid: 3}\n"}) {
    test::write_text(dir / "bad.yaml", bad);
    EXPECT_THROW(read_cell(dir / "bad.yaml"), CellError) << bad;
  }
  const Cell example = read_cell(std::filesystem::path(COVERPATH_SOURCE_DIR) / "examples" / "cell_setups.yaml");
  EXPECT_TRUE(example.setup_search.enabled);
  EXPECT_EQ(example.setup_search.max_setups, 3);
  for (const char* bad : {"setups: many\n", "setups: []\n", "setups:\n  - {rpy: [0, 0]}\n", "setups:\n  - {spin: 1}\n",
                          "setup_search: {turns: 0}\n"}) {
    test::write_text(dir / "bad.yaml", bad);
    try {
      read_cell(dir / "bad.yaml");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const CellError& e) {
      EXPECT_NE(std::string(e.what()).find("setup"), std::string::npos) << e.what();
    }
  }
}

// ---- whole plans --------------------------------------------------------------

using test::small_run;
using test::SmallRun;

// A ball far enough out that the arm reaches its near side only.
Cell far_cell() {
  Cell cell = default_cell();
  cell.part_position_m = Eigen::Vector3d(0.36, 0.0, 0.08);
  return cell;
}

const RobotOptions kClosed{.part_closed = true};

// Every kept viewpoint is blown in the setup it is given to: the dwell's
// TCP is that setup's pose of its planned tip and jet, and every move of that
// setup's trajectory is free when re-checked 10x finer, in that setup's cell.
void expect_each_setup_holds(const RobotPlan& plan, const TriMesh& part, const Cell& cell) {
  std::size_t kept = 0;
  for (std::size_t s = 0; s < plan.setups.size(); ++s) {
    const SetupPlan& sp = plan.setups[s];
    const PlacedPart placed = place_part(part, cell.in_setup(sp.setup));
    EXPECT_TRUE(placed.part_pose.isApprox(sp.part_pose));
    const CollisionChecker checker(placed.cell, placed.part_in_base, kClosed);
    ASSERT_FALSE(sp.moves.empty());
    EXPECT_NEAR((sp.moves.front().from - cell.home).norm(), 0.0, 1e-12);
    EXPECT_NEAR((sp.moves.back().to - cell.home).norm(), 0.0, 1e-12);
    for (const TimedMove& m : sp.moves) {
      for (const Joints& q : test::dense_configurations(sp.moves, m, 0.1 * kClosed.check_step_rad,
                                                        cell.robot.max_velocity.maxCoeff())) {
        ASSERT_FALSE(checker.in_collision(q)) << "setup " << s << ": " << checker.explain(q);
      }
      if (m.viewpoint < 0) continue;
      ++kept;
      const RobotViewpoint& r = plan.viewpoints[static_cast<std::size_t>(m.viewpoint)];
      EXPECT_EQ(r.setup, static_cast<std::int32_t>(s));
      const Eigen::Isometry3d tcp = forward_kinematics(cell.robot, m.from) * Eigen::Translation3d(0, 0, cell.tool.length_m);
      EXPECT_NEAR((tcp.translation() - sp.part_pose * r.chosen_position).norm(), 0.0, 1e-6);
      EXPECT_NEAR((tcp.linear().col(2) - sp.part_pose.linear() * r.chosen_direction).norm(), 0.0, 1e-6);
    }
  }
  EXPECT_EQ(kept, plan.order.size());
}

TEST(Setups, TheFarSideIsKeptWithASecondSetupTurnedAbout) {
  const SmallRun run = small_run(0.03, 24);
  const Cell one = far_cell();
  const RobotPlan single = plan_robot(run.part, run.view, run.tour, one, kClosed);
  ASSERT_EQ(single.setups.size(), 1u);
  ASSERT_GT(single.unrecoverable, 0) << "the far side should be out of reach in one setup";
  ASSERT_LT(single.unrecoverable, 24);

  Cell two = one;
  two.setups = {coverpath::Setup{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), "as placed", 0.0},
                coverpath::Setup{Eigen::Vector3d(0, 0, M_PI), Eigen::Vector3d::Zero(), "turned", 0.0}};
  const RobotPlan listed = plan_robot(run.part, run.view, run.tour, two, kClosed);
  ASSERT_EQ(listed.setups.size(), 2u);
  ASSERT_TRUE(listed.choice.has_value());
  // Everything either setup reaches is kept; turning about the vertical
  // cannot bring the underside, over the holder, into reach.
  EXPECT_EQ(listed.choice->reached, listed.choice->reachable_by_any);
  EXPECT_EQ(static_cast<std::int32_t>(listed.order.size()), listed.choice->reached);
  EXPECT_LT(listed.unrecoverable, single.unrecoverable / 2) << single.unrecoverable;
  for (const RobotViewpoint& r : listed.viewpoints) {
    if (r.status == RobotStatus::kUnrecoverable) {
      EXPECT_NE(r.reason.find("every setup"), std::string::npos) << r.reason;
    }
  }
  expect_each_setup_holds(listed, run.part, two);
  EXPECT_NE(listed.setups[1].instruction.find("180.0 deg"), std::string::npos) << listed.setups[1].instruction;

  Cell automatic = one;
  automatic.setup_search.enabled = true;
  const RobotPlan chosen = plan_robot(run.part, run.view, run.tour, automatic, kClosed);
  ASSERT_TRUE(chosen.choice.has_value());
  EXPECT_LE(chosen.setups.size(), 2u);
  EXPECT_EQ(chosen.choice->reached, chosen.choice->reachable_by_any);
  EXPECT_EQ(chosen.unrecoverable, 0);
  EXPECT_GE(chosen.setups.size(), 2u);  // one pose of a ball cannot reach both sides
  expect_each_setup_holds(chosen, run.part, automatic);
  // Deterministic: the same choice, order and trajectory again.
  const RobotPlan again = plan_robot(run.part, run.view, run.tour, automatic, kClosed);
  ASSERT_EQ(again.setups.size(), chosen.setups.size());
  EXPECT_EQ(again.order, chosen.order);
  for (std::size_t s = 0; s < chosen.setups.size(); ++s) {
    EXPECT_EQ(again.setups[s].setup.rpy_rad, chosen.setups[s].setup.rpy_rad);
    EXPECT_EQ(again.setups[s].execution_s, chosen.setups[s].execution_s);
  }
  // The artifacts say which setup each part belongs to.
  const Json trajectory = trajectory_to_json(chosen, automatic);
  ASSERT_EQ(trajectory["setups"].size(), chosen.setups.size());
  EXPECT_FALSE(trajectory["setups"][1]["instruction"].get<std::string>().empty());
  const Json report = robot_report(chosen, automatic);
  EXPECT_EQ(report["setups"].size(), chosen.setups.size());
  EXPECT_EQ(report["setup_choice"]["candidates"].size(), chosen.choice->candidates.size());
  const std::string toolpath = toolpath_yaml(chosen, automatic);
  EXPECT_NE(toolpath.find("setups:"), std::string::npos);
  EXPECT_NE(toolpath.find("instruction:"), std::string::npos);
}

TEST(Placement, BringsAPartOutOfReachBackAndNeverIntoAnything) {
  const SmallRun run = small_run(0.03, 16);
  Cell cell = default_cell();
  cell.part_position_m = Eigen::Vector3d(0.9, 0.0, 0.08);  // beyond the UR3e's reach
  cell.placement.enabled = true;
  // A crate on half of the search region: the part must not be put into it.
  Obstacle crate;
  crate.name = "crate";
  crate.size = Eigen::Vector3d(0.2, 0.2, 0.1);
  crate.pose.translation() = Eigen::Vector3d(0.25, 0.25, 0.05);
  cell.obstacles.push_back(crate);
  const RobotPlan plan = plan_robot(run.part, run.view, run.tour, cell, kClosed);
  ASSERT_EQ(plan.setups.size(), 1u);
  const PlacementResult& p = plan.setups[0].placement;
  ASSERT_TRUE(p.searched);
  EXPECT_EQ(p.start_reached, 0);
  EXPECT_GT(p.reached, 8);
  EXPECT_GT(p.evaluations, 1 + cell.placement.radii * cell.placement.azimuths);
  EXPECT_EQ(static_cast<std::int32_t>(plan.order.size()) + plan.transitions.failed, p.reached);
  // Where it stands: inside the ring sector, at the cell's height, clear of
  // the crate, the table, the holder and the arm at home.
  const Eigen::Vector3d at = p.position_m;
  const double arm = std::abs(cell.robot.a2) + std::abs(cell.robot.a3);
  EXPECT_GE(at.head<2>().norm(), 0.5 * arm - 1e-9);
  EXPECT_LE(at.head<2>().norm(), 0.9 * arm + 1e-9);
  EXPECT_LE(std::abs(std::atan2(at.y(), at.x())), M_PI / 2 + 1e-9);
  EXPECT_DOUBLE_EQ(at.z(), 0.08);
  Cell placed = cell.in_setup(plan.setups[0].setup);
  EXPECT_NEAR((placed.part_position_m - at).norm(), 0.0, 1e-12);
  const PlacedPart part = place_part(run.part, placed);
  const CollisionChecker checker(part.cell, part.part_in_base, kClosed);
  EXPECT_EQ(checker.part_contact(), "");
  EXPECT_EQ(checker.explain(cell.home), "");
  EXPECT_NE(plan.setups[0].instruction.find("bottom centre at"), std::string::npos);
  // A part placed into the crate is seen to touch it.
  placed.part_position_m = Eigen::Vector3d(0.25, 0.25, 0.08);
  const PlacedPart inside = place_part(run.part, placed);
  EXPECT_NE(CollisionChecker(inside.cell, inside.part_in_base, kClosed).part_contact().find("crate"), std::string::npos);
}

TEST(Setups, APartTheArmCannotClearInAnyPoseIsRefusedUpFront) {
  Cell cell = default_cell();
  cell.setup_search.enabled = true;
  try {
    check_cell(test::make_icosphere(2, 0.6), cell, kClosed);  // 1.2 m across, through the arm
    ADD_FAILURE() << "accepted";
  } catch (const CellError& e) {
    EXPECT_NE(std::string(e.what()).find("home"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--units"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(check_cell(test::make_icosphere(2, 0.03), cell, kClosed));
  // A part standing in an obstacle is refused as well, whatever the setups.
  Obstacle post;
  post.name = "post";
  post.size = Eigen::Vector3d(0.05, 0.05, 0.5);
  post.pose.translation() = cell.part_position_m + Eigen::Vector3d(0.02, 0, 0);
  cell.obstacles.push_back(post);
  for (const bool automatic : {false, true}) {
    cell.setup_search.enabled = automatic;
    try {
      check_cell(test::make_icosphere(2, 0.03), cell, kClosed);
      ADD_FAILURE() << "a part inside a post was accepted";
    } catch (const CellError& e) {
      EXPECT_NE(std::string(e.what()).find("touches obstacle 'post'"), std::string::npos) << e.what();
    }
  }
}

TEST(Setups, WithoutTheKeyTheArtifactsKeepTheirOneSetupForm) {
  const SmallRun run = small_run(0.03, 12);
  const Cell cell = default_cell();
  const RobotPlan plan = plan_robot(run.part, run.view, run.tour, cell, kClosed);
  const Json trajectory = trajectory_to_json(plan, cell);
  EXPECT_FALSE(trajectory.contains("setups"));
  EXPECT_TRUE(trajectory.contains("points"));
  EXPECT_FALSE(robot_report(plan, cell).contains("setups"));
  EXPECT_EQ(toolpath_yaml(plan, cell).find("setups:"), std::string::npos);
  EXPECT_EQ(trajectory_csv(plan, cell).rfind("time_s,", 0), 0u);
}

}  // namespace
}  // namespace coverpath
