#include "joint_planner.h"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include "coverpath/robot/trajectory.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <numeric>

namespace coverpath::detail {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

Joints to_joints(const ob::State* s, int dof) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  Joints q(dof);
  for (int j = 0; j < dof; ++j) q[j] = v[j];
  return q;
}

// OMPL's samplers draw their seeds from one global generator, in whatever
// order threads create them; a sampler seeded per search keeps every search
// reproducible on its own, so searches can run in parallel.
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

// One RRTConnect run at OMPL resolution `step_rad`; every segment of the
// shortcut result re-checked with the checker's own step.
JointPlan search(const CollisionChecker& checker, const ArmModel& robot, const Joints& start, const Joints& goal,
                 double step_rad, double range_rad, double time_s, std::int64_t check_budget,
                 std::uint_fast32_t seed) {
  JointPlan plan;
  const int n = robot.dof(), roll = robot.roll_joint();
  auto space = std::make_shared<ob::RealVectorStateSpace>(n);
  ob::RealVectorBounds bounds(n);
  for (int j = 0; j < n; ++j) {
    bounds.setLow(j, robot.lower[j]);
    bounds.setHigh(j, robot.upper[j]);
  }
  // The last joint turns only the round wrist and nozzle about their axis,
  // which no collision sees: with both ends at the same angle (the free roll
  // holds it) the search keeps it there instead of wandering in one more
  // dimension.
  const bool hold_roll = start[roll] == goal[roll];
  if (hold_roll) {
    bounds.setLow(roll, start[roll] - 1e-9);
    bounds.setHigh(roll, start[roll] + 1e-9);
  }
  space->setBounds(bounds);
  space->setStateSamplerAllocator(
      [seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });
  og::SimpleSetup setup(space);
  std::atomic<std::int64_t> checks{0};
  setup.setStateValidityChecker([&](const ob::State* s) {
    ++checks;
    return !checker.in_collision(to_joints(s, n));
  });
  // OMPL's resolution is a share of the space's extent (its diagonal): a step
  // of step_rad in L2 bounds every joint's step by the same.
  setup.getSpaceInformation()->setStateValidityCheckingResolution(step_rad / space->getMaximumExtent());
  ob::ScopedState<> a(space), b(space);
  for (int j = 0; j < n; ++j) {
    a[j] = start[j];
    b[j] = goal[j];
  }
  setup.setStartAndGoalStates(a, b);
  auto planner = std::make_shared<og::RRTConnect>(setup.getSpaceInformation());
  planner->setRange(range_rad);
  setup.setPlanner(planner);
  // A budget of checks, not of time, ends the search: the same on any machine.
  // The wall time is only a safety net.
  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerTerminationCondition stop([&] {
    if (checks.load() > check_budget) return true;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() <= time_s) return false;
    plan.time_limited = true;
    return true;
  });
  if (setup.solve(stop) != ob::PlannerStatus::EXACT_SOLUTION) return plan;
  plan.found_path = true;
  std::vector<Joints> path;
  for (const ob::State* s : setup.getSolutionPath().getStates()) {
    path.push_back(to_joints(s, n));
    if (hold_roll) path.back()[roll] = start[roll];
  }
  path.front() = start;
  path.back() = goal;
  plan.waypoints = quickest_shortcut(checker, path, robot.max_velocity, robot.max_acceleration);
  plan.solved = true;
  for (std::size_t k = 1; k < plan.waypoints.size() && plan.solved; ++k) {
    plan.solved = checker.motion_free(plan.waypoints[k - 1], plan.waypoints[k]);
  }
  if (!plan.solved) plan.waypoints.clear();
  return plan;
}

}  // namespace

std::vector<Joints> quickest_shortcut(const CollisionChecker& checker, const std::vector<Joints>& path,
                                     const Joints& max_velocity, const Joints& max_acceleration) {
  const std::size_t n = path.size();
  if (n <= 2) return path;
  auto seconds = [&](std::size_t i, std::size_t j) {
    return time_move(path[i], path[j], max_velocity, max_acceleration, 0.0).duration_s;
  };
  // best[j]: the quickest way from the start to waypoint j by straight jumps
  // between the path's waypoints. The jumps into j are tried quickest first,
  // so the first free one is the best and the rest need no check.
  std::vector<double> best(n, 0.0);
  std::vector<std::size_t> from(n, 0);
  std::vector<std::size_t> order;
  for (std::size_t j = 1; j < n; ++j) {
    order.resize(j);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::vector<double> via(j);
    for (std::size_t i = 0; i < j; ++i) via[i] = best[i] + seconds(i, j);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return via[a] != via[b] ? via[a] < via[b] : a < b; });
    for (const std::size_t i : order) {
      // The path's own step (i = j − 1) is the search's, checked at its resolution.
      if (i + 1 == j || checker.motion_free(path[i], path[j])) {
        best[j] = via[i];
        from[j] = i;
        break;
      }
    }
  }
  std::vector<Joints> out;
  for (std::size_t j = n - 1;; j = from[j]) {
    out.push_back(path[j]);
    if (j == 0) break;
  }
  std::reverse(out.begin(), out.end());
  return out;
}

JointPlan plan_joint_motion(const CollisionChecker& checker, const ArmModel& robot, const Joints& start,
                            const Joints& goal, double check_step_rad, double range_rad, std::int64_t check_budget, double time_s,
                            std::uint64_t seed) {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_ERROR); });
  const auto t0 = std::chrono::steady_clock::now();
  JointPlan plan;
  // No way into or out of a collision: OMPL would sample a goal tree that
  // cannot start until the wall-time net stops it, spending no checks.
  if (checker.in_collision(start) || checker.in_collision(goal)) return plan;
  bool time_limited = false;
  // A coarse search first (3× the check step; the result is re-checked at
  // the full resolution), then a fine one only if that re-check fails.
  for (const double coarse : {3.0, 1.0}) {
    const double left = time_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (left <= 0.0) {
      time_limited = true;
      break;
    }
    plan = search(checker, robot, start, goal, coarse * check_step_rad, range_rad, left, check_budget,
                  static_cast<std::uint_fast32_t>(seed * 2654435761u + (coarse > 1.5 ? 1 : 2)));
    time_limited = time_limited || plan.time_limited;
    // A coarse search that ran out of its budget found no way: a finer one
    // would only spend the budget again (328 of 328 times on a cramped part).
    if (plan.solved || !plan.found_path) break;
  }
  plan.time_limited = time_limited;
  plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

}  // namespace coverpath::detail
