// The independent re-check of a written trajectory (issue 20). The CLI plans
// a part; then a model that shares no code with CollisionChecker, the
// library's kinematics or its timing (tests/support/trajectory_recheck.h)
// reads trajectory.json, viewpoints.json and toolpath.yaml and proves the
// continuous motion clear of the part, the cell and the arm itself.
#include "coverpath/io/read_mesh.h"
#include "coverpath/robot/cell.h"
#include "support/fixtures.h"
#include "support/trajectory_recheck.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <random>

namespace coverpath {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;

// Sanitizer builds run this code some 50x slower: they re-check the Bunny's
// low-resolution closed version and sample the brute-force pass. The default
// build runs everything in full.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSlowBuild = true;
#else
constexpr bool kSlowBuild = false;
#endif

// ---- the distances, against brute force ------------------------------------------

Vector3d random_point(std::mt19937_64& rng, double s) {
  std::uniform_real_distribution<double> u(-s, s);
  return {u(rng), u(rng), u(rng)};
}

// Every distance is a minimum of its two sets: no sampled pair is closer, and
// the closest sampled pair is within the sampling's resolution.
TEST(RecheckDistances, AreTheMinimaOfTheirSets) {
  std::mt19937_64 rng(20);
  constexpr int kSeg = 40, kTri = 30;
  int touching = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Vector3d p0 = random_point(rng, 0.2), p1 = random_point(rng, 0.2);
    const Vector3d a = random_point(rng, 0.2), b = random_point(rng, 0.2), c = random_point(rng, 0.2);
    const double d = test::segment_triangle_distance(p0, p1, a, b, c);
    double brute = 1e300;
    for (int i = 0; i <= kSeg; ++i) {
      const Vector3d x = p0 + (p1 - p0) * (double(i) / kSeg);
      for (int u = 0; u <= kTri; ++u)
        for (int v = 0; u + v <= kTri; ++v) {
          const Vector3d y = a + (b - a) * (double(u) / kTri) + (c - a) * (double(v) / kTri);
          brute = std::min(brute, (x - y).norm());
        }
    }
    const double resolution = (p1 - p0).norm() / kSeg + std::max({(b - a).norm(), (c - a).norm()}) / kTri;
    ASSERT_LE(d, brute + 1e-12) << "trial " << trial;
    ASSERT_GE(d, brute - resolution) << "trial " << trial;
    touching += d == 0.0;
    // A segment through an interior point of the triangle touches it.
    std::uniform_real_distribution<double> w(0.05, 0.9);
    const double wu = w(rng), wv = (1.0 - wu) * w(rng);
    const Vector3d inside = a + wu * (b - a) + wv * (c - a), n = (b - a).cross(c - a).normalized();
    const Vector3d dir = (n + 0.8 * random_point(rng, 1.0).normalized()).normalized();
    if (std::abs(dir.dot(n)) > 0.05) {
      EXPECT_NEAR(test::segment_triangle_distance(inside - 0.03 * dir, inside + 0.05 * dir, a, b, c), 0.0, 1e-15);
    }
    // Segment to segment, against its own samples.
    double brute_ss = 1e300;
    for (int i = 0; i <= kSeg; ++i)
      for (int k = 0; k <= kSeg; ++k) {
        brute_ss =
            std::min(brute_ss, (p0 + (p1 - p0) * (double(i) / kSeg) - (a + (b - a) * (double(k) / kSeg))).norm());
      }
    const double ss = test::segment_segment_distance(p0, p1, a, b);
    ASSERT_LE(ss, brute_ss + 1e-12);
    ASSERT_GE(ss, brute_ss - ((p1 - p0).norm() + (b - a).norm()) / kSeg);
  }
  EXPECT_GT(touching, 10);  // random triangles and segments do meet

  // Box and cylinder: against points on their surfaces and the inside test.
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() =
        Eigen::Quaterniond(Eigen::Vector4d(random_point(rng, 1.0).homogeneous()).normalized()).toRotationMatrix();
    pose.translation() = random_point(rng, 0.05);
    std::uniform_real_distribution<double> s(0.02, 0.15);
    const Vector3d size(s(rng), s(rng), s(rng));
    const double radius = 0.5 * size.x(), length = size.z();
    const Vector3d p0 = random_point(rng, 0.2), p1 = random_point(rng, 0.2);
    double box_brute = 1e300, cylinder_brute = 1e300;
    bool box_inside = false, cylinder_inside = false;
    constexpr int n = 24;
    for (int i = 0; i <= kSeg; ++i) {
      const Vector3d x = pose.inverse() * Vector3d(p0 + (p1 - p0) * (double(i) / kSeg));
      box_inside |= (x.cwiseAbs().array() <= 0.5 * size.array()).all();
      cylinder_inside |= std::hypot(x.x(), x.y()) <= radius && std::abs(x.z()) <= 0.5 * length;
      for (int u = 0; u <= n; ++u)
        for (int v = 0; v <= n; ++v) {
          const double fu = double(u) / n - 0.5, fv = double(v) / n - 0.5;
          for (int axis = 0; axis < 3; ++axis)
            for (const double side : {-0.5, 0.5}) {
              Vector3d y;
              y[axis] = side;
              y[(axis + 1) % 3] = fu;
              y[(axis + 2) % 3] = fv;
              box_brute = std::min(box_brute, (x - y.cwiseProduct(size)).norm());
            }
          const double phi = 2.0 * M_PI * u / n;
          const Vector3d side(radius * std::cos(phi), radius * std::sin(phi), length * fv);
          const Vector3d cap(radius * (v / double(n)) * std::cos(phi), radius * (v / double(n)) * std::sin(phi),
                             (u % 2 ? 0.5 : -0.5) * length);
          cylinder_brute = std::min({cylinder_brute, (x - side).norm(), (x - cap).norm()});
        }
    }
    const double seg = (p1 - p0).norm() / kSeg, box_res = seg + size.norm() / n;
    const double box = test::segment_box_distance(p0, p1, pose, size);
    if (box_inside) {
      EXPECT_EQ(box, 0.0);
    } else {
      EXPECT_LE(box, box_brute + 1e-12) << "trial " << trial;
      EXPECT_GE(box, box_brute - box_res) << "trial " << trial;
    }
    const double cylinder = test::segment_cylinder_distance(p0, p1, pose, radius, length);
    if (cylinder_inside) {
      EXPECT_EQ(cylinder, 0.0);
    } else {
      EXPECT_LE(cylinder, cylinder_brute + 1e-12) << "trial " << trial;
      EXPECT_GE(cylinder, cylinder_brute - seg - 2.0 * (M_PI * radius + length) / n) << "trial " << trial;
    }
  }
}

// The exact distance of a point from a solid cylinder (axial and radial gaps).
double point_cylinder_distance(const Vector3d& p, const test::SolidCylinder& c) {
  const Vector3d d = p - c.centre;
  const double s = d.dot(c.axis);
  return std::hypot(std::max(0.0, std::abs(s) - c.half_length), std::max(0.0, (d - s * c.axis).norm() - c.radius));
}

test::SolidCylinder random_cylinder(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> s(0.005, 0.08);
  return {random_point(rng, 0.05), random_point(rng, 1.0).normalized(), s(rng), s(rng)};
}

// The nozzle's bounds are bounds (never above the distance) and tight
// (within the brute force's resolution; any value ≤ 0 means they meet), on random pairs and on the flat end
// nearly parallel to a face, where alternating projections crawl.
TEST(RecheckDistances, CylinderBoundsAreTightLowerBounds) {
  std::mt19937_64 rng(21);
  constexpr int n = 30;
  int separated = 0, meeting = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const test::SolidCylinder c = random_cylinder(rng);
    // Triangle.
    const Vector3d a = random_point(rng, 0.15), b = random_point(rng, 0.15), t = random_point(rng, 0.15);
    double brute = 1e300;
    for (int u = 0; u <= n; ++u)
      for (int v = 0; u + v <= n; ++v) {
        brute = std::min(brute, point_cylinder_distance(a + (b - a) * (double(u) / n) + (t - a) * (double(v) / n), c));
      }
    const double tri_res = std::max((b - a).norm(), (t - a).norm()) / n;
    const double d = test::cylinder_triangle_distance(c, a, b, t);
    ASSERT_LE(d, brute + 1e-12) << "trial " << trial;
    ASSERT_GE(std::max(d, 0.0), brute - tri_res - 1e-9) << "trial " << trial;
    if (brute > tri_res) {
      ASSERT_GT(d, 0.0) << "trial " << trial;
      ++separated;
    } else {
      meeting += d <= 0.0;
    }
    // Box, sampled through its volume.
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() =
        Eigen::Quaterniond(Eigen::Vector4d(random_point(rng, 1.0).homogeneous()).normalized()).toRotationMatrix();
    pose.translation() = random_point(rng, 0.1);
    std::uniform_real_distribution<double> size(0.01, 0.12);
    const Vector3d edges(size(rng), size(rng), size(rng));
    constexpr int m = 12;
    double box_brute = 1e300;
    for (int i = 0; i <= m; ++i)
      for (int j = 0; j <= m; ++j)
        for (int k = 0; k <= m; ++k) {
          const Vector3d local = (Vector3d(i, j, k) / m - Vector3d::Constant(0.5)).cwiseProduct(edges);
          box_brute = std::min(box_brute, point_cylinder_distance(pose * local, c));
        }
    const double box = test::cylinder_box_distance(c, pose, edges);
    ASSERT_LE(box, box_brute + 1e-12) << "trial " << trial;
    ASSERT_GE(std::max(box, 0.0), box_brute - 0.5 * edges.norm() / m - 1e-9) << "trial " << trial;
    // Capsule: a segment's distance less the radius.
    const Vector3d p0 = random_point(rng, 0.15), p1 = random_point(rng, 0.15);
    const double r = size(rng) * 0.5;
    double cap_brute = 1e300;
    for (int i = 0; i <= 200; ++i)
      cap_brute = std::min(cap_brute, point_cylinder_distance(p0 + (p1 - p0) * (i / 200.0), c));
    cap_brute = std::max(0.0, cap_brute - r);
    const double capsule = test::cylinder_capsule_distance(c, p0, p1, r);
    ASSERT_LE(capsule, cap_brute + 1e-12) << "trial " << trial;
    ASSERT_GE(std::max(capsule, 0.0), cap_brute - (p1 - p0).norm() / 400.0 - 1e-9) << "trial " << trial;
    // Cylinder: sampled on the other's axis and disks.
    const test::SolidCylinder o = random_cylinder(rng);
    const Vector3d x = o.axis.unitOrthogonal(), y = o.axis.cross(x);
    double cyl_brute = 1e300;
    for (int i = 0; i <= 40; ++i)
      for (int k = 0; k <= 6; ++k)
        for (int phi = 0; phi < 24; ++phi) {
          const double w = 2.0 * M_PI * phi / 24, rr = o.radius * k / 6.0;
          const Vector3d q =
              o.centre + o.axis * (o.half_length * (2.0 * i / 40 - 1.0)) + rr * (std::cos(w) * x + std::sin(w) * y);
          cyl_brute = std::min(cyl_brute, point_cylinder_distance(q, c));
        }
    const double cyl = test::cylinder_cylinder_distance(c, o);
    ASSERT_LE(cyl, cyl_brute + 1e-12) << "trial " << trial;
    ASSERT_GE(std::max(cyl, 0.0), cyl_brute - o.half_length / 20 - o.radius * (1.0 / 6 + M_PI / 24) - 1e-9)
        << "trial " << trial;
  }
  EXPECT_GT(separated, 200);
  EXPECT_GT(meeting, 10);

  // The flat end over a face tilted by θ, h below its centre along the
  // face's normal: the lowest rim point is h − r sin θ away.
  for (const double theta : {0.0, 1e-4, 1e-3, 1e-2, 0.1, 0.5}) {
    const double h = 0.01, r = 0.01;
    const test::SolidCylinder c{Vector3d(0, 0, 0.075), Vector3d::UnitZ(), 0.075, r};
    const Vector3d normal(std::sin(theta), 0.0, std::cos(theta)), u = normal.unitOrthogonal(), w = normal.cross(u);
    const Vector3d centre = -h * normal;
    const double d = test::cylinder_triangle_distance(c, centre + 0.3 * u, centre - 0.15 * u + 0.26 * w,
                                                      centre - 0.15 * u - 0.26 * w);
    EXPECT_NEAR(d, h - r * std::sin(theta), 1e-9) << "theta " << theta;
    EXPECT_LE(d, h - r * std::sin(theta) + 1e-15) << "theta " << theta;
  }
}

// ---- the plan, from the CLI ----------------------------------------------------------

struct PlanRun {
  std::unique_ptr<test::TempDir> dir;
  fs::path out, mesh;
  int code = -1;
  std::string log;
};

// Plans `mesh` with the CLI's default cell (the re-check's cell too).
PlanRun plan_with_cli(const fs::path& mesh, const std::string& options) {
  PlanRun r;
  r.dir = std::make_unique<test::TempDir>();
  r.out = *r.dir / "out";
  r.mesh = mesh;
  const fs::path log = *r.dir / "cli.log";
  const std::string command = test::cli_path().string() + " -q plan " + mesh.string() + " " + options + " -o " +
                              r.out.string() + " > " + log.string() + " 2>&1 < /dev/null";
  const int status = std::system(command.c_str());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.log = test::read_text(log);
  return r;
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

Vector3d vec3(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

// The part as the plan read it (the units it chose), in the part's frame.
TriMesh plan_part(const PlanRun& run) {
  const nlohmann::json report = read_json(run.out / "report.json");
  return read_mesh(run.mesh, {.units = parse_units(report["input"]["units"].get<std::string>())}).mesh;
}

// Everything the plan's files claim, checked by the independent model; the
// figures are printed. `result` (optional) receives the re-check's; the
// collision pass covers [0, until_s].
void expect_plan_independently_sound(const PlanRun& run, const std::string& label,
                                     test::RecheckResult* result = nullptr,
                                     double until_s = std::numeric_limits<double>::infinity(),
                                     const Cell& cell = default_cell()) {
  const TriMesh part = plan_part(run);
  const test::TrajectoryRecheck model(cell, part);
  const test::TrajectoryFile file = test::read_trajectory_json(run.out / "trajectory.json");
  const test::PiecewiseMotion motion(file);
  const nlohmann::json views = read_json(run.out / "viewpoints.json");
  const nlohmann::json report = read_json(run.out / "report.json");
  const std::vector<test::ToolpathPose> toolpath = test::read_toolpath_yaml(run.out / "toolpath.yaml");

  // The file itself: points at most 0.1 s apart, from home back to home.
  EXPECT_EQ(file.robot, cell.robot.name);
  EXPECT_EQ(file.times.front(), 0.0);
  EXPECT_NEAR(file.duration_s, file.times.back(), 1e-12);
  for (std::size_t k = 1; k < file.times.size(); ++k) EXPECT_LE(file.times[k] - file.times[k - 1], 0.1 + 1e-9) << k;
  EXPECT_LE((file.positions.front() - cell.home).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((file.positions.back() - cell.home).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE(file.velocities.front().norm() + file.velocities.back().norm(), 1e-12);

  // Constant acceleration between points reproduces every next position, and
  // each published acceleration belongs to an interval beside it: exactly on
  // straight moves. On a blend the acceleration turns continuously; the
  // points are published so that the model stays within 1e-6 rad of the path
  // (TimedPath::knots; the re-check's travel counts the rest), and the
  // published acceleration, the path's own, and an interval's constant one
  // are each within 5 % of the limit of the knots' model between them.
  const bool blended = report["robot"]["motion"]["blended_corners"].get<int>() > 0;
  EXPECT_LE(motion.worst_position_gap_rad(), blended ? 1.5e-6 : 1e-10);
  EXPECT_LE(motion.worst_acceleration_gap(), blended ? 0.1 * cell.robot.max_acceleration.maxCoeff() : 1e-9);
  // Limits, the extremes inside intervals included.
  EXPECT_LE(motion.worst_velocity_ratio(cell.robot.max_velocity * cell.speed_scale), 1.0 + 1e-9);
  EXPECT_LE(motion.worst_acceleration_ratio(cell.robot.max_acceleration * cell.speed_scale), 1.0 + 1e-9);
  EXPECT_LE(motion.worst_limit_excess_rad(cell.robot.lower, cell.robot.upper), 1e-12);

  // The placement by the documented rule is the one the plan reports.
  const nlohmann::json& pose = report["robot"]["part_pose_in_base"];
  const nlohmann::json& xyzw = pose["quaternion_xyzw"];
  const Eigen::Quaterniond reported(xyzw[3].get<double>(), xyzw[0].get<double>(), xyzw[1].get<double>(),
                                    xyzw[2].get<double>());
  EXPECT_LE((model.part_pose().translation() - vec3(pose["position"])).norm(), 1e-12);
  EXPECT_LE((model.part_pose().linear() - reported.toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-12);

  // At every dwell: the arm holds still, and this model's arm puts the nozzle
  // tip where the plan says it is (two kinematics agree on where the arm is).
  std::map<std::int32_t, const nlohmann::json*> by_cluster;
  for (const auto& v : views["viewpoints"]) by_cluster[v["cluster"].get<std::int32_t>()] = &v;
  ASSERT_EQ(file.dwells.size(), toolpath.size());
  EXPECT_EQ(static_cast<std::int64_t>(file.dwells.size()), report["robot"]["kept_viewpoints"].get<std::int64_t>());
  double worst_tip = 0.0, worst_toolpath = 0.0, worst_rotation = 0.0;
  for (std::size_t k = 0; k < file.dwells.size(); ++k) {
    const test::TrajectoryFile::Dwell& d = file.dwells[k];
    EXPECT_NEAR(d.duration_s, cell.dwell_s, 1e-12);
    const Joints q = motion.position(d.start_s + 0.5 * d.duration_s);
    for (std::size_t i = 0; i < file.times.size(); ++i) {
      if (file.times[i] < d.start_s - 1e-12 || file.times[i] > d.start_s + d.duration_s + 1e-12) continue;
      EXPECT_LE((file.positions[i] - q).cwiseAbs().maxCoeff(), 1e-12) << "dwell " << k;
      if (d.duration_s > 0.0) EXPECT_LE(file.velocities[i].cwiseAbs().maxCoeff(), 1e-12) << "dwell " << k;
    }
    ASSERT_TRUE(by_cluster.contains(d.cluster));
    const nlohmann::json& v = *by_cluster[d.cluster];
    ASSERT_TRUE(v.contains("configuration")) << "cluster " << d.cluster;
    ASSERT_EQ(v["configuration"].size(), static_cast<std::size_t>(cell.robot.dof())) << "cluster " << d.cluster;
    Joints planned(cell.robot.dof());
    for (int j = 0; j < cell.robot.dof(); ++j) planned[j] = v["configuration"][j].get<double>();
    EXPECT_LE((planned - q).cwiseAbs().maxCoeff(), 1e-12) << "cluster " << d.cluster;
    const Eigen::Isometry3d tcp = model.tcp(q);
    const Vector3d tip = model.part_pose() * vec3(v["chosen_position"]);
    const Vector3d jet = model.part_pose().linear() * vec3(v["chosen_direction"]);
    worst_tip = std::max({worst_tip, (tcp.translation() - tip).norm(), (tcp.linear().col(2) - jet).norm()});
    // toolpath.yaml: same order, 9 decimals.
    EXPECT_EQ(toolpath[k].cluster, d.cluster);
    worst_toolpath = std::max(worst_toolpath, (tcp.translation() - toolpath[k].tcp.translation()).norm());
    worst_rotation =
        std::max(worst_rotation, Eigen::AngleAxisd(tcp.linear().transpose() * toolpath[k].tcp.linear()).angle());
  }
  EXPECT_LE(worst_tip, 1e-9);
  EXPECT_LE(worst_toolpath, 1e-9);  // 9 decimals per coordinate: at most 0.87e-9 m
  EXPECT_LE(worst_rotation, 1e-8);

  // The start is outside the part, so a clearance that never drops to zero
  // keeps every body outside all the way.
  EXPECT_TRUE(model.outside_part(cell.home));
  const test::RecheckResult r = model.run(motion, {.until_s = until_s});
  EXPECT_EQ(r.colliding_evaluations, 0) << r.first_collision << " at t = " << r.first_collision_s << " s";
  EXPECT_GT(r.min_clearance_m, 0.0);
  EXPECT_GT(r.certified_min_m, 0.0);
  EXPECT_LE(r.certified_min_m, r.min_clearance_m);
  EXPECT_GT(r.samples, static_cast<std::int64_t>(std::min(until_s, file.duration_s) / 1e-3));

  std::printf(
      "[recheck] %s: %zu points, %.1f s, %zu dwells, %d hole(s) capped; dwell TCP within %.1e m of "
      "viewpoints.json, %.1e m / %.1e rad of toolpath.yaml; motion model gap %.1e rad\n",
      label.c_str(), file.times.size(), file.duration_s, file.dwells.size(), model.capped_holes(), worst_tip,
      worst_toolpath, worst_rotation, motion.worst_position_gap_rad());
  std::printf(
      "[recheck] %s: min clearance over the 1 ms samples %.2f mm at t = %.3f s (%s / %s); continuous "
      "motion certified >= %.2f mm\n",
      label.c_str(), 1e3 * r.min_clearance_m, r.min_at_s, r.min_body.c_str(), r.min_other.c_str(),
      1e3 * r.certified_min_m);
  std::printf(
      "[recheck] %s: %lld evaluations (%lld to pin the minimum) for %lld samples at 1 ms (%.1fx fewer), "
      "%.2f s\n",
      label.c_str(), static_cast<long long>(r.evaluations), static_cast<long long>(r.refining_evaluations),
      static_cast<long long>(r.samples), double(r.samples) / double(std::max<std::int64_t>(1, r.evaluations)),
      r.seconds);
  if (result != nullptr) *result = r;
}

// A small closed ball the CLI plans in seconds: the re-check runs without the catalogue.
const PlanRun& ball_plan() {
  static const PlanRun run = [] {
    static test::TempDir mesh_dir;
    const fs::path mesh = mesh_dir / "ball.ply";
    test::write_ply_binary(mesh, test::make_icosphere(3, 0.03));
    return plan_with_cli(mesh, "--units m --clusters 24 --paper");  // 24 viewpoints: fast
  }();
  return run;
}

// With dwell_s 0 the program is one blended time-optimal path that passes
// each viewpoint on the move: the independent model finds it free, its tip
// at each viewpoint's pose at the instant the file gives, and every limit kept.
TEST(TrajectoryRecheck, BallPassedWithoutDwellingIsIndependentlyCollisionFree) {
  test::TempDir dir;
  const fs::path mesh = dir / "ball.ply", cell_file = dir / "cell.yaml";
  test::write_ply_binary(mesh, test::make_icosphere(3, 0.03));
  test::write_text(cell_file, "dwell_s: 0\n");
  const PlanRun run = plan_with_cli(mesh, "--units m --clusters 24 --paper --cell " + cell_file.string());
  ASSERT_EQ(run.code, 0) << run.log;
  const nlohmann::json report = read_json(run.out / "report.json");
  EXPECT_GT(report["robot"]["motion"]["blended_corners"].get<int>(), 12);
  EXPECT_LT(report["robot"]["execution_s"].get<double>(), report["robot"]["motion"]["rest_to_rest_s"].get<double>());
  Cell cell = default_cell();
  cell.dwell_s = 0.0;
  expect_plan_independently_sound(run, "ball, no dwell", nullptr, std::numeric_limits<double>::infinity(), cell);
}

TEST(TrajectoryRecheck, BallTrajectoryIsIndependentlyCollisionFree) {
  const PlanRun& run = ball_plan();
  ASSERT_EQ(run.code, 0) << run.log;
  test::RecheckResult r;
  expect_plan_independently_sound(run, "ball", &r);
  EXPECT_LT(r.evaluations, r.samples);  // conservative advancement skips most samples

  // Every 1 ms sample by brute force: none below the certified bound, and
  // their minimum is the one the advancement found.
  const test::TrajectoryRecheck model(default_cell(), plan_part(run));
  const test::PiecewiseMotion motion(test::read_trajectory_json(run.out / "trajectory.json"));
  const std::int64_t stride = kSlowBuild ? 10 : 1;
  const auto n = static_cast<std::int64_t>(std::floor(motion.end_s() / 1e-3)) / stride;
  const double brute = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, n + 1), 1e300,
      [&](const tbb::blocked_range<std::int64_t>& range, double best) {
        for (std::int64_t k = range.begin(); k != range.end(); ++k) {
          const double t = std::min(motion.end_s(), 1e-3 * static_cast<double>(k * stride));
          best = std::min(best, model.clearance(motion.position(t)).value_m());
        }
        return best;
      },
      [](double a, double b) { return std::min(a, b); });
  EXPECT_GE(brute, r.certified_min_m);
  if (stride == 1) {
    EXPECT_NEAR(brute, r.min_clearance_m, 1e-12);
  } else {
    EXPECT_GE(brute, r.min_clearance_m - 1e-12);
  }
}

// The motion bound behind the advancement: no point of any body moves
// farther than Σ_j R_j |Δq_j| on a straight joint move, from anywhere.
// The largest share of the bound any point used over random moves; fails the
// test where a point moves farther than the bound allows.
double motion_bound_share(const Cell& cell, const std::string& label) {
  const test::TrajectoryRecheck model(cell, test::make_icosphere(1, 0.01));
  const Joints& reach = model.reach_bound_m();
  const int n = cell.robot.dof();
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), step(-0.05, 0.05), unit(-1.0, 1.0);
  double tightest = 0.0;  // largest share of the bound a point used
  for (int trial = 0; trial < 2000; ++trial) {
    Joints q(n), dq(n);
    for (int j = 0; j < n; ++j) {
      q[j] = angle(rng);
      dq[j] = trial % 7 == 0 ? (j == trial % n ? step(rng) : 0.0) : step(rng);  // single joints too
    }
    const auto before = model.frames(q), after = model.frames(q + dq);
    const double bound = reach.dot(dq.cwiseAbs());
    for (const test::RecheckBody& b : model.bodies()) {
      for (int k = 0; k < 8; ++k) {
        // A point of the body's surface: on its axis, pushed out by its radius.
        const Vector3d on_axis = b.a + (b.b - b.a) * (k / 7.0);
        const Vector3d p = on_axis + b.radius * Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
        const double moved = (after[b.frame] * p - before[b.frame] * p).norm();
        EXPECT_LE(moved, bound * (1 + 1e-12) + 1e-15) << label << ": " << b.name << " trial " << trial;
        if (moved > bound * (1 + 1e-12) + 1e-15) return tightest;
        if (bound > 0.0) tightest = std::max(tightest, moved / bound);
      }
    }
  }
  std::printf("[recheck] %s: motion bound R =", label.c_str());
  for (int j = 0; j < n; ++j) std::printf(" %.3f", reach[j]);
  std::printf(" m; largest share used %.2f\n", tightest);
  return tightest;
}

TEST(TrajectoryRecheck, TheMotionBoundHoldsForRandomMoves) {
  EXPECT_GT(motion_bound_share(default_cell(), "ur3e"), 0.5);  // a bound, not a gross over-estimate
}

// A cell file that drives the example URDF arm `urdf` (examples/robots/).
fs::path urdf_cell_file(const fs::path& dir, const std::string& urdf, const std::string& home) {
  const fs::path cell = dir / ("cell_" + urdf + ".yaml");
  test::write_text(cell, "robot:\n  urdf: " + (fs::path(COVERPATH_SOURCE_DIR) / "examples" / "robots" / urdf).string() +
                             "\n  tip_link: flange\nhome: " + home + "\n");
  return cell;
}

struct UrdfArm {
  const char* urdf;
  const char* home;
};
// An industrial 6-axis arm and a 7-axis one, each at a home clear of the table.
const UrdfArm kUrdfArms[] = {{"abb_irb120.urdf", "[0, 0, 0, 0, 1.0, 0]"},
                             {"franka_panda.urdf", "[0, -0.785, 0, -2.356, 0, 1.571, 0.785]"}};

// The generic bound (a URDF arm's joints by their offsets) holds, if less
// tightly than the UR's DH one.
TEST(TrajectoryRecheck, TheMotionBoundHoldsForUrdfArms) {
  test::TempDir dir;
  for (const UrdfArm& arm : kUrdfArms) {
    const Cell cell = read_cell_file(urdf_cell_file(dir.path(), arm.urdf, arm.home)).cell;
    EXPECT_GT(motion_bound_share(cell, arm.urdf), 0.2) << arm.urdf;
  }
}

// The ball planned by a URDF arm, 6 and 7 axes, passes the same re-check as
// the UR's: the dwell tips by this model's own product over the chain's
// joints, every limit, and the dense clearance along the whole program.
TEST(TrajectoryRecheck, UrdfArmsBallTrajectoriesAreIndependentlyCollisionFree) {
  test::TempDir dir;
  const fs::path mesh = dir / "ball.ply";
  test::write_ply_binary(mesh, test::make_icosphere(3, 0.03));
  for (const UrdfArm& arm : kUrdfArms) {
    const fs::path cell_file = urdf_cell_file(dir.path(), arm.urdf, arm.home);
    const PlanRun run = plan_with_cli(mesh, "--units m --clusters 24 --paper --cell " + cell_file.string());
    ASSERT_EQ(run.code, 0) << run.log;
    const Cell cell = read_cell_file(cell_file).cell;
    const nlohmann::json report = read_json(run.out / "report.json");
    EXPECT_GE(report["robot"]["kept_viewpoints"].get<int>(), 20) << arm.urdf;
    expect_plan_independently_sound(run, arm.urdf, nullptr, std::numeric_limits<double>::infinity(), cell);
  }
}

TEST(TrajectoryRecheck, BunnyTrajectoryIsIndependentlyCollisionFree) {
  const fs::path dir = test::catalogue_dir();
  const bool ci = std::getenv("CI") != nullptr;
  // Sanitizer builds plan the Bunny itself too slowly: they take its closed
  // low-resolution version and re-check the whole of its trajectory.
  const fs::path bunny = dir / (kSlowBuild ? "tiny_bunny_closed.ply" : "bun_zipper.ply");
  if (dir.empty() || !fs::is_regular_file(bunny)) {
    const std::string why = dir.empty() ? "COVERPATH_TEST_MESHES is not set" : bunny.string() + " is missing";
    if (ci) FAIL() << why << ": in CI the Bunny's re-check must run";
    GTEST_SKIP() << why;
  }
  // The low-resolution one has no units; at 10 cm it is close to the real one's size.
  const PlanRun run = plan_with_cli(bunny, kSlowBuild ? "--units cm" : "");
  ASSERT_EQ(run.code, 0) << run.log;
  expect_plan_independently_sound(run, bunny.filename().string(), nullptr, std::numeric_limits<double>::infinity());
}

// ---- the re-check can fail ---------------------------------------------------------------

// What "a body left out of the model would go unseen" means: the plan is
// re-checked against a world the planner did not know. Each must be caught.
TEST(TrajectoryRecheck, CatchesWhatThePlannerDidNotKnow) {
  const PlanRun& run = ball_plan();
  ASSERT_EQ(run.code, 0) << run.log;
  const TriMesh part = plan_part(run);
  const test::PiecewiseMotion motion(test::read_trajectory_json(run.out / "trajectory.json"));

  // A nozzle 7 cm longer than the planned one: at a 5 cm standoff it runs
  // into the part at the first dwell.
  Cell longer = default_cell();
  longer.tool.length_m += 0.07;
  const test::RecheckResult tool = test::TrajectoryRecheck(longer, part).run(motion);
  EXPECT_GT(tool.colliding_evaluations, 0);
  EXPECT_EQ(tool.first_collision, "nozzle / part");
  EXPECT_LT(tool.certified_min_m, 0.0);
  std::printf("[recheck] longer nozzle: %lld colliding evaluations, first at t = %.3f s (%s), min clearance %.1f mm\n",
              static_cast<long long>(tool.colliding_evaluations), tool.first_collision_s, tool.first_collision.c_str(),
              1e3 * tool.min_clearance_m);

  // A box the planner never saw, where the wrist passes half way to the first viewpoint.
  const test::TrajectoryFile file = test::read_trajectory_json(run.out / "trajectory.json");
  ASSERT_FALSE(file.dwells.empty());
  const double t_mid = 0.5 * file.dwells.front().start_s;
  Cell intruded = default_cell();
  const test::TrajectoryRecheck plain(intruded, part);
  Obstacle box;
  box.name = "intruder";
  box.shape = Obstacle::Shape::kBox;
  box.size = Vector3d(0.03, 0.03, 0.03);
  box.pose.translation() = plain.frames(motion.position(t_mid))[5].translation();
  intruded.obstacles.push_back(box);
  const test::TrajectoryRecheck with_box(intruded, part);
  ASSERT_GT(with_box.clearance(intruded.home).value_m(), 0.0) << "the box must not sit on the home pose";
  const test::RecheckResult hit = with_box.run(motion);
  EXPECT_GT(hit.colliding_evaluations, 0);
  EXPECT_NE(hit.first_collision.find("intruder"), std::string::npos) << hit.first_collision;
  EXPECT_LE(hit.first_collision_s, t_mid);
  std::printf("[recheck] intruder box: %lld colliding evaluations, first at t = %.3f s (%s)\n",
              static_cast<long long>(hit.colliding_evaluations), hit.first_collision_s, hit.first_collision.c_str());

  // A trajectory point moved off its motion is seen by the kinematic check.
  test::TrajectoryFile tampered = file;
  const std::size_t k = tampered.times.size() / 2;
  tampered.positions[k][1] += 1e-4;
  EXPECT_GT(test::PiecewiseMotion(tampered).worst_position_gap_rad(), 5e-5);
}

// A home configuration inside the part is reported by the parity test.
TEST(TrajectoryRecheck, AStartInsideThePartIsSeen) {
  const TriMesh box = test::make_cube(4.0);  // 4 m: the whole arm inside it
  Cell cell = default_cell();
  cell.obstacles.clear();
  cell.holder = false;
  cell.part_position_m = Vector3d(0.0, 0.0, -2.0);
  const test::TrajectoryRecheck model(cell, box);
  EXPECT_FALSE(model.outside_part(cell.home));
  EXPECT_GT(model.clearance(cell.home).value_m(), 0.0);  // no surface near: only parity sees it
  const test::TrajectoryRecheck open_box(cell, TriMesh(box.vertices(), box.faces().topRows(10)));
  EXPECT_EQ(open_box.capped_holes(), 1);  // the missing side, capped
  EXPECT_FALSE(open_box.outside_part(cell.home));
}

}  // namespace
}  // namespace coverpath
