// The robot stage with the default cell (the paper's UR3e set-up) on the
// Bunny and a printed part in mm: counts, execution time, planning time, and
// collision checks per second with the share of time spent checking.
//
// Side by side in one run:
// - the capsule-against-part test: FCL (GJK per triangle pair, the old way)
//   against our segment-triangle tree, on the same random capsules;
// - the whole stage with one setup, as the cell places the part (the old
//   way), and with `setups: auto` (the planner turns the part over);
// - each of those sequenced as the paper does (the geodesic tour's order,
//   I discrete rotations per ray) and by joint time with the free roll
//   (issue 15: <= 1.0 s per executed viewpoint on the Bunny with a 0.5 s
//   dwell, <= 2 % of the legs via home, robot planning <= 3 s);
// - the motion rest to rest (the paper's) against time-optimal and blended,
//   with the 0.5 s dwell (the detours' via-points) and with none (the
//   nozzle passing every viewpoint on the move).
// Meshes: the Bunny and the fan shroud, or those named on the command line.
// Targets: the whole stage <= 10 s on the Bunny (issue 6); with `auto`,
// every viewpoint kept in at most 2 setups on the Bunny, and the whole plan
// at most 3x as long as with one setup (issue 13). Needs COVERPATH_TEST_MESHES.
#include "coverpath/pipeline.h"
#include "bench_support.h"
#include "robot/detail/capsule_mesh.h"

#include <fcl/fcl.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>
#include <random>
#include <thread>

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Random capsules of link size around the part's surface (the region where
// the box test cannot decide): FCL and the tree must agree on every one.
void compare_capsule_tests(const coverpath::TriMesh& part, const char* name) {
  const coverpath::detail::CapsuleMesh tree(part);
  auto bvh = std::make_shared<fcl::BVHModel<fcl::RSSd>>();
  bvh->beginModel();
  for (std::int32_t f = 0; f < part.num_faces(); ++f) {
    const Eigen::Vector3d a = part.vertex(part.faces()(f, 0)), b = part.vertex(part.faces()(f, 1)),
                          c = part.vertex(part.faces()(f, 2));
    if ((b - a).cross(c - a).squaredNorm() == 0.0) continue;  // FCL's GJK invents contacts with zero-area faces
    bvh->addTriangle(a, b, c);
  }
  bvh->endModel();
  const fcl::CollisionObjectd surface(bvh, fcl::Transform3d::Identity());
  fcl::CollisionRequestd request;
  request.gjk_solver_type = fcl::GST_INDEP;
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<std::int32_t> face(0, part.num_faces() - 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double scale = part.diagonal();
  struct Capsule {
    Eigen::Vector3d a, b;
    double r;
  };
  std::vector<Capsule> capsules;
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3d at = part.centroid(face(rng)) + 0.05 * scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized() * 0.1 * scale;
    capsules.push_back({at - 0.5 * axis, at + 0.5 * axis, 0.02 * scale * (1.0 + u(rng))});
  }
  std::vector<char> by_fcl(capsules.size()), by_tree(capsules.size());
  auto t = Clock::now();
  for (std::size_t k = 0; k < capsules.size(); ++k) {
    const Capsule& c = capsules[k];
    fcl::Transform3d pose = fcl::Transform3d::Identity();
    pose.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), c.b - c.a).toRotationMatrix();
    pose.translation() = 0.5 * (c.a + c.b);
    const fcl::CollisionObjectd object(std::make_shared<fcl::Capsuled>(c.r, (c.b - c.a).norm()), pose);
    fcl::CollisionResultd result;
    fcl::collide(&object, &surface, request, result);
    by_fcl[k] = result.isCollision();
  }
  const double fcl_s = since(t);
  t = Clock::now();
  for (std::size_t k = 0; k < capsules.size(); ++k) by_tree[k] = tree.touches(capsules[k].a, capsules[k].b, capsules[k].r);
  const double tree_s = since(t);
  // Where the two disagree, every triangle decides (the exact distance).
  std::size_t disagree = 0, tree_right = 0, hits = 0;
  for (std::size_t k = 0; k < capsules.size(); ++k) {
    hits += by_tree[k];
    if (by_fcl[k] == by_tree[k]) continue;
    ++disagree;
    double brute = std::numeric_limits<double>::infinity();
    for (std::int32_t f = 0; f < part.num_faces(); ++f) {
      brute = std::min(brute, coverpath::detail::segment_triangle_distance_squared(
                                  capsules[k].a, capsules[k].b, part.vertex(part.faces()(f, 0)),
                                  part.vertex(part.faces()(f, 1)), part.vertex(part.faces()(f, 2))));
    }
    tree_right += (brute < capsules[k].r * capsules[k].r) == static_cast<bool>(by_tree[k]);
  }
  std::printf("%s: capsule vs part, %zu capsules near the surface (%zu touching): FCL %.2f us each, tree %.2f us "
              "each (%.1fx); %zu disagree, and in %zu of them every triangle's exact distance sides with the tree\n",
              name, capsules.size(), hits, 1e6 * fcl_s / capsules.size(), 1e6 * tree_s / capsules.size(),
              fcl_s / tree_s, disagree, tree_right);
}

void print_stage(const char* label, const coverpath::RobotPlan& p) {
  std::printf("  %s: %zu viewpoints -> %lld reachable, %lld corrected, %lld unrecoverable; kept %zu\n", label,
              p.viewpoints.size(), static_cast<long long>(p.reachable), static_cast<long long>(p.corrected),
              static_cast<long long>(p.unrecoverable), p.order.size());
  const double legs = std::max(1, p.transitions.straight + p.transitions.planned);
  std::printf("    execution %.1f s = %.3f s per kept viewpoint; transitions %d straight, %d detours (%d via home, "
              "%.1f %% of the legs; %d OMPL runs, %.2f s), %d failed\n",
              p.execution_s, p.execution_s / std::max<std::size_t>(1, p.order.size()), p.transitions.straight,
              p.transitions.planned, p.transitions.via_home, 100.0 * p.transitions.via_home / legs,
              p.transitions.searched, p.transitions.search_seconds, p.transitions.failed);
  std::printf("    sequence %s: moves %.1f s by the metric (tour order %.1f s, lower bound %.1f s)\n",
              p.ordered_by_joint_time ? "by joint time" : "in tour order", p.dp_cost_s, p.tour_order_cost_s,
              p.lower_bound_s);
  std::printf("    planning %.2f s = setups %.2f + configurations %.2f + sequence %.2f + transitions %.2f\n", p.seconds,
              p.seconds_setups, p.seconds_configurations, p.seconds_sequence, p.seconds_transitions);
  if (p.choice) {
    std::printf("    %zu setups of %zu candidates, reaching %d of the %d viewpoints any candidate reaches\n",
                p.setups.size(), p.choice->candidates.size(), p.choice->reached, p.choice->reachable_by_any);
    for (const coverpath::SetupPlan& s : p.setups) {
      std::printf("      %s: %zu kept, execution %.1f s\n", s.setup.label.c_str(), s.order.size(), s.execution_s);
    }
  }
  std::printf("    %lld collision checks, %.0f checks/s per thread, %.0f %% of the stage's thread time checking\n",
              static_cast<long long>(p.collision_checks), p.collision_checks / p.collision_seconds,
              100.0 * p.collision_seconds / (std::max(1u, std::thread::hardware_concurrency()) * p.seconds));
}

// How the program was timed (robot/time_optimal.h): its execution beside the
// same legs stopping at every waypoint, and what checking and timing the
// blends cost.
void print_motion(const coverpath::RobotPlan& p) {
  std::printf("    motion %s: %.1f s, rest to rest %.1f s (%.1f %% quicker); %d corners blended, %d kept sharp "
              "(their blend collides); timed in %.2f s\n",
              p.blend_rad > 0.0 ? "blended" : "rest to rest", p.execution_s, p.rest_to_rest_s,
              100.0 * (1.0 - p.execution_s / std::max(1e-9, p.rest_to_rest_s)), p.blended_corners, p.sharp_corners,
              p.seconds_motion);
}

// The paper's way of sequencing (issue 15's "today"): the geodesic tour's
// order, I discrete rotations about each ray as nodes of the layered graph,
// and a stop at every waypoint.
coverpath::PlanOptions paper_sequence(coverpath::PlanOptions o) {
  o.robot.order_by_joint_time = false;
  o.robot.free_roll = false;
  o.robot.blend_rad = 0.0;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const auto dir = coverpath::bench::mesh_dir_or_exit("bench_robot");
  std::vector<std::string> names{"bun_zipper.ply", "prusa_fan_shroud.stl"};
  if (argc > 1) names.assign(argv + 1, argv + argc);
  for (const std::string& name : names) {
    coverpath::PlanOptions options;  // every stage, the default cell
    coverpath::PlanOptions automatic = options;
    automatic.cell.setup_search.enabled = true;
    struct Run {
      const char* label;
      coverpath::PlanOptions options;
      std::optional<coverpath::PlanResult> result;
      double seconds = 0.0;
    };
    std::vector<Run> runs;
    runs.push_back({"one setup, tour order (before)", paper_sequence(options), {}, 0.0});
    runs.push_back({"one setup, joint time", options, {}, 0.0});
    runs.push_back({"setups: auto, tour order (before)", paper_sequence(automatic), {}, 0.0});
    runs.push_back({"setups: auto, joint time", automatic, {}, 0.0});
    // Passing the viewpoints without a dwell: rest to rest, and blended through them.
    coverpath::PlanOptions passing = automatic;
    passing.cell.dwell_s = 0.0;
    coverpath::PlanOptions passing_stops = passing;
    passing_stops.robot.blend_rad = 0.0;
    runs.push_back({"setups: auto, dwell 0, rest to rest", passing_stops, {}, 0.0});
    runs.push_back({"setups: auto, dwell 0, blended through", passing, {}, 0.0});
    for (Run& r : runs) {
      const auto start = Clock::now();
      r.result.emplace(coverpath::run_plan(dir / name, r.options));
      r.seconds = since(start);
    }
    compare_capsule_tests(coverpath::place_part(runs[0].result->input.mesh, options.cell).part_in_base, name.c_str());
    std::printf("%s:\n", name.c_str());
    for (const Run& r : runs) {
      print_stage(r.label, *r.result->robot);
      print_motion(*r.result->robot);
    }
    for (const Run& r : runs) {
      const coverpath::RobotPlan& p = *r.result->robot;
      std::printf("%s, %s: keeps %zu of %zu in %zu setup(s), delivered %.1f %%, execution %.1f s (%.3f s per "
                  "viewpoint), robot planning %.2f s, whole plan %.2f s\n",
                  name.c_str(), r.label, p.order.size(), p.viewpoints.size(), p.setups.size(),
                  r.result->delivered_coverage->coverage_pct, p.execution_s,
                  p.execution_s / std::max<std::size_t>(1, p.order.size()), p.seconds, r.seconds);
    }
  }
  return 0;
}
