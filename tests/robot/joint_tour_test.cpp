// Ordering by joint time (issue 15): the local search never loses against
// its seed, stays above its lower bound, keeps every viewpoint once, avoids
// legs priced as detours, and the round nozzle's free roll holds joint 6
// without moving the jet.
#include "coverpath/robot/robot_plan.h"
#include "robot/detail/configurations.h"
#include "robot/detail/joint_tour.h"
#include "robot/detail/layered_graph.h"
#include "robot/detail/sequence.h"
#include "support/small_run.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

namespace coverpath {
namespace {

using detail::LegPrices;
using detail::Node;
using detail::Sequence;

// n viewpoints strung along a curve through joint space (so that an order
// exists that is far better than a random one), each with 1 to 4
// configurations: the nearby point and far-off branches.
std::vector<std::vector<Node>> strung_nodes(const Cell& cell, std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> count(1, 4);
  std::vector<std::vector<Node>> nodes(n);
  for (std::size_t v = 0; v < n; ++v) {
    Joints along = cell.home;
    const double s = static_cast<double>(v) / static_cast<double>(n);
    along[0] += 2.0 * s;
    along[1] += 0.4 * std::sin(6.0 * s);
    along[3] += 0.3 * std::cos(4.0 * s);
    for (int k = count(rng); k-- > 0;) {
      Joints q = along;
      for (int j = 0; j < 5; ++j) q[j] += (k == 0 ? 0.03 : 0.6) * u(rng);
      nodes[v].push_back({q, 0.0});
    }
  }
  return nodes;
}

// The seed as the plan builds it: this order, the layered graph's configurations.
Sequence seeded(const Cell& cell, const std::vector<std::int32_t>& order, const std::vector<std::vector<Node>>& nodes) {
  return detail::sequence_configurations(cell, order, nodes, false);
}

// Every permutation and every configuration of a tiny instance: the optimum.
double exhaustive(const Cell& cell, std::vector<std::int32_t> order, const std::vector<std::vector<Node>>& nodes) {
  std::sort(order.begin(), order.end());
  double best = std::numeric_limits<double>::infinity();
  do {
    best = std::min(best, seeded(cell, order, nodes).cost);
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

TEST(JointTour, NeverWorseThanItsSeedAndNeverBelowItsBound) {
  const Cell cell = default_cell();
  for (const std::uint64_t trial : {1u, 2u, 3u, 4u, 5u}) {
    std::mt19937_64 rng(trial);
    const std::size_t n = 10 + 15 * trial;
    const auto nodes = strung_nodes(cell, n, rng);
    std::vector<std::int32_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);  // a poor seed
    const Sequence seed = seeded(cell, order, nodes);
    LegPrices none;
    const detail::JointTour tour = detail::order_by_joint_time(cell, seed, nodes, none);
    EXPECT_NEAR(tour.seed_cost, seed.cost, 1e-9);
    EXPECT_LT(tour.sequence.cost, 0.7 * seed.cost) << "a shuffled seed leaves much to gain";
    const double bound = detail::joint_tour_lower_bound(cell, order, nodes, tour.sequence.cost);
    EXPECT_GT(bound, detail::joint_tour_lower_bound(cell, order, nodes)) << "Held-Karp tightens the two-leg bound";
    EXPECT_LE(bound, tour.sequence.cost + 1e-9);
    // Each viewpoint once, in one of its own configurations, unwrapped from its predecessor.
    std::vector<std::int32_t> sorted = tour.sequence.order;
    std::sort(sorted.begin(), sorted.end());
    std::vector<std::int32_t> all(n);
    std::iota(all.begin(), all.end(), 0);
    EXPECT_EQ(sorted, all);
    const detail::Metric metric(cell);
    double sum = 0.0;
    Joints at = cell.home;
    for (std::size_t k = 0; k < n; ++k) {
      const Node& node = nodes[tour.sequence.order[k]][tour.sequence.node[k]];
      EXPECT_NEAR(metric(tour.sequence.configs[k], node.q), 0.0, 1e-12);
      sum += metric(at, tour.sequence.configs[k]);
      at = tour.sequence.configs[k];
    }
    sum += metric(at, cell.home);
    EXPECT_NEAR(sum, tour.sequence.cost, 1e-9);
    // Started from its own result, it finds nothing more to do.
    const detail::JointTour again = detail::order_by_joint_time(cell, tour.sequence, nodes, none);
    EXPECT_LE(again.sequence.cost, tour.sequence.cost + 1e-9);
  }
}

TEST(JointTour, TheBoundIsBelowTheExhaustiveOptimumOfTinyInstances) {
  const Cell cell = default_cell();
  for (const std::uint64_t trial : {7u, 8u, 9u, 10u}) {
    std::mt19937_64 rng(trial);
    const auto nodes = strung_nodes(cell, 6, rng);
    std::vector<std::int32_t> order{3, 0, 5, 1, 4, 2};
    const double optimum = exhaustive(cell, order, nodes);
    LegPrices none;
    const double found = detail::order_by_joint_time(cell, seeded(cell, order, nodes), nodes, none).sequence.cost;
    const double two_legs = detail::joint_tour_lower_bound(cell, order, nodes);
    const double held_karp = detail::joint_tour_lower_bound(cell, order, nodes, found);
    EXPECT_LE(two_legs, optimum + 1e-9);
    EXPECT_LE(held_karp, optimum + 1e-9);
    EXPECT_GE(held_karp, two_legs);
    EXPECT_GE(found, optimum - 1e-9);
    EXPECT_LE(found, 1.05 * optimum) << "6 stops: local search lands at or near the optimum";
  }
}

// Four stops on a line in joint space: home, 0, 1, 2, 3 is the quick order.
// With the leg 1–2 priced as a long detour, the tour goes round it.
TEST(JointTour, ALegPricedAsADetourIsAvoided) {
  const Cell cell = default_cell();
  std::vector<std::vector<Node>> nodes(4);
  for (int v = 0; v < 4; ++v) {
    Joints q = cell.home;
    q[0] += 0.3 * (v + 1);
    nodes[static_cast<std::size_t>(v)] = {{q, 0.0}};
  }
  const std::vector<std::int32_t> order{0, 1, 2, 3};
  const Sequence seed = seeded(cell, order, nodes);
  LegPrices free;
  EXPECT_EQ(detail::order_by_joint_time(cell, seed, nodes, free).sequence.order, order);
  LegPrices blocked;
  blocked.record(LegPrices::key(1, 0, 2, 0), 100.0);
  EXPECT_EQ(blocked.seconds.count(LegPrices::key(2, 0, 1, 0)), 1u) << "the key is the same both ways";
  const detail::JointTour tour = detail::order_by_joint_time(cell, seed, nodes, blocked);
  EXPECT_GT(tour.seed_cost, 100.0);
  EXPECT_LT(tour.sequence.cost, 10.0);
  const auto& o = tour.sequence.order;
  for (std::size_t k = 1; k < o.size(); ++k) EXPECT_FALSE(std::min(o[k - 1], o[k]) == 1 && std::max(o[k - 1], o[k]) == 2);
  EXPECT_NEAR(detail::priced_cost(cell, tour.sequence, nodes, blocked), tour.sequence.cost, 1e-9);
}

// A joint whose range spans two turns compares the shortest way round even
// past a full turn, and unwrapping never turns a joint a full turn that the
// time does not ask for.
TEST(JointTour, TheMetricTakesTheShortWayAndUnwrappingTheLeastTurning) {
  const Cell cell = default_cell();
  const detail::Metric metric(cell);
  Joints a = Joints::Zero(6), b = Joints::Zero(6);
  a[0] = 4.0;
  b[0] = -2.5;  // 6.5 rad apart as given, more than a turn: the nearest equivalent is 6.5 − 2π away
  EXPECT_NEAR(metric(a, b), metric.joint_time(0, 6.5 - 2.0 * M_PI), 1e-12);
  EXPECT_NEAR(metric(a, b), metric.exact(a, detail::nearest_equivalent(cell.robot, metric, a, b)), 1e-12);
  // Joint 1 decides a long move (5.5 rad with no shorter equivalent inside
  // its limits, slower than joint 6's full turn); joint 6 is at 0 at both
  // ends, and a full turn of it would take no longer: it must stay.
  Joints from = cell.home, to = cell.home;
  from[0] = -6.0;
  to[0] = -0.5;
  ASSERT_GT(metric.joint_time(0, 5.5), metric.joint_time(5, 2.0 * M_PI));
  const Joints q = detail::nearest_equivalent(cell.robot, metric, from, to);
  EXPECT_EQ(q[5], cell.home[5]);
  EXPECT_NEAR(q[0], to[0], 1e-12);
}

// The nozzle is round: with the free roll every configuration holds joint 6
// at home's angle, and reaches the same tip and jet as the paper's θ = 0
// rotation of the same branch.
TEST(JointTour, TheFreeRollHoldsJointSixAndKeepsTheJet) {
  const test::SmallRun run = test::small_run(0.03, 12);
  const Cell cell = default_cell();
  const PlacedPart placed = place_part(run.part, cell);
  RobotOptions free_roll{.part_closed = true};
  RobotOptions paper = free_roll;
  paper.free_roll = false;
  const CollisionChecker checker(placed.cell, placed.part_in_base, free_roll);
  const RayCaster caster(run.part);
  int compared = 0;
  for (const Viewpoint& v : run.view.viewpoints) {
    const detail::ViewpointRays rays = detail::usable_rays(run.part, caster, run.view.candidates, v, free_roll.theta_r_rad);
    const detail::Reach held = detail::reach(checker, placed.cell, free_roll, placed.part_pose, v, rays, detail::Search::kAll);
    const detail::Reach turned = detail::reach(checker, placed.cell, paper, placed.part_pose, v, rays, detail::Search::kAll);
    EXPECT_EQ(held.ray, turned.ray) << "the roll decides no collision";
    if (held.ray < 0) continue;
    EXPECT_LE(held.nodes.size(), 8u);
    for (const Node& n : held.nodes) {
      EXPECT_EQ(n.q[5], cell.home[5]);
      // The same joints 1–5 among the paper's rotations, with joint 6 turned by θ.
      const bool found = std::any_of(turned.nodes.begin(), turned.nodes.end(), [&](const Node& t) {
        return (t.q.head<5>() - n.q.head<5>()).cwiseAbs().maxCoeff() < 1e-9;
      });
      EXPECT_TRUE(found);
      const Eigen::Isometry3d tcp = forward_kinematics(cell.robot, n.q) * Eigen::Translation3d(0, 0, cell.tool.length_m);
      const Eigen::Vector3d ray = rays.rays[static_cast<std::size_t>(held.ray)].ray;
      EXPECT_NEAR((tcp.translation() - placed.part_pose * (v.surface_point + rays.standoff_m * ray)).norm(), 0.0, 1e-9);
      EXPECT_NEAR((tcp.linear().col(2) + placed.part_pose.linear() * ray).norm(), 0.0, 1e-9);
      EXPECT_GE(n.theta, 0.0);
      EXPECT_LT(n.theta, 2.0 * M_PI);
      ++compared;
    }
  }
  EXPECT_GT(compared, 6);
}

}  // namespace
}  // namespace coverpath
