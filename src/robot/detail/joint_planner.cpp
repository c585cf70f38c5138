#include "joint_planner.h"

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <mutex>

namespace coverpath::detail {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

Joints to_joints(const ob::State* s) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  Joints q;
  for (int j = 0; j < 6; ++j) q[j] = v[j];
  return q;
}

// One RRTConnect run at OMPL resolution `step_rad`, simplified; every
// segment re-checked with the checker's own step.
JointPlan search(const CollisionChecker& checker, const UrModel& robot, const Joints& start, const Joints& goal,
                 double step_rad, double time_s) {
  JointPlan plan;
  auto space = std::make_shared<ob::RealVectorStateSpace>(6);
  ob::RealVectorBounds bounds(6);
  for (int j = 0; j < 6; ++j) {
    bounds.setLow(j, robot.lower[j]);
    bounds.setHigh(j, robot.upper[j]);
  }
  space->setBounds(bounds);
  og::SimpleSetup setup(space);
  setup.setStateValidityChecker([&](const ob::State* s) { return !checker.in_collision(to_joints(s)); });
  // OMPL's resolution is a share of the space's extent (its diagonal): a step
  // of step_rad in L2 bounds every joint's step by the same.
  setup.getSpaceInformation()->setStateValidityCheckingResolution(step_rad / space->getMaximumExtent());
  ob::ScopedState<> a(space), b(space);
  for (int j = 0; j < 6; ++j) {
    a[j] = start[j];
    b[j] = goal[j];
  }
  setup.setStartAndGoalStates(a, b);
  setup.setPlanner(std::make_shared<og::RRTConnect>(setup.getSpaceInformation()));
  if (setup.solve(time_s) != ob::PlannerStatus::EXACT_SOLUTION) return plan;
  setup.simplifySolution(std::min(0.1, 0.25 * time_s));
  og::PathGeometric& path = setup.getSolutionPath();
  for (const ob::State* s : path.getStates()) plan.waypoints.push_back(to_joints(s));
  plan.waypoints.front() = start;
  plan.waypoints.back() = goal;
  plan.solved = true;
  for (std::size_t k = 1; k < plan.waypoints.size() && plan.solved; ++k) {
    plan.solved = checker.motion_free(plan.waypoints[k - 1], plan.waypoints[k]);
  }
  if (!plan.solved) plan.waypoints.clear();
  return plan;
}

}  // namespace

JointPlan plan_joint_motion(const CollisionChecker& checker, const UrModel& robot, const Joints& start,
                            const Joints& goal, double check_step_rad, double time_s, std::uint64_t seed) {
  static std::once_flag once;
  std::call_once(once, [seed] {
    ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
    ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed == 0 ? 1 : seed));
  });
  const auto t0 = std::chrono::steady_clock::now();
  JointPlan plan;
  // A coarse search first (3× the check step; the result is re-checked at
  // the full resolution), then a fine one if that re-check fails.
  for (const double coarse : {3.0, 1.0}) {
    const double left = time_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (left <= 0.0) break;
    plan = search(checker, robot, start, goal, coarse * check_step_rad, left);
    if (plan.solved) break;
  }
  plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

}  // namespace coverpath::detail
