// The robot stage with the default cell (the paper's UR3e set-up) on the
// Bunny and a printed part in mm: counts, execution time, planning time, and
// collision checks per second with the share of time spent checking.
//
// Side by side in one run:
// - the capsule-against-part test: FCL (GJK per triangle pair, the old way)
//   against our segment-triangle tree, on the same random capsules;
// - the whole stage with one setup, as the cell places the part (the old
//   way), and with `setups: auto` (the planner turns the part over).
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
  std::printf("    execution %.1f s (sequence lower bound %.1f s); transitions %d straight, %d detours (%d OMPL "
              "runs, %.2f s), %d failed\n",
              p.execution_s, p.dp_cost_s, p.transitions.straight, p.transitions.planned, p.transitions.searched,
              p.transitions.search_seconds, p.transitions.failed);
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

}  // namespace

int main() {
  const auto dir = coverpath::bench::mesh_dir_or_exit("bench_robot");
  for (const char* name : {"bun_zipper.ply", "prusa_fan_shroud.stl"}) {
    coverpath::PlanOptions options;  // every stage, the default cell
    auto start = Clock::now();
    const coverpath::PlanResult one = coverpath::run_plan(dir / name, options);
    const double one_s = since(start);
    compare_capsule_tests(coverpath::place_part(one.input.mesh, options.cell).part_in_base, name);
    coverpath::PlanOptions automatic = options;
    automatic.cell.setup_search.enabled = true;
    start = Clock::now();
    const coverpath::PlanResult many = coverpath::run_plan(dir / name, automatic);
    const double many_s = since(start);
    print_stage("one setup", *one.robot);
    print_stage("setups: auto", *many.robot);
    std::printf("%s: one setup keeps %zu of %zu viewpoints, delivered %.1f %%, plan %.2f s; auto keeps %zu in %zu "
                "setups, delivered %.1f %%, plan %.2f s (%.2fx)\n",
                name, one.robot->order.size(), one.robot->viewpoints.size(), one.delivered_coverage->coverage_pct,
                one_s, many.robot->order.size(), many.robot->setups.size(), many.delivered_coverage->coverage_pct,
                many_s, many_s / one_s);
  }
  return 0;
}
