// The robot stage with the default cell (the paper's UR3e set-up) on the
// Bunny and a printed part in mm: counts, execution time, planning time, and
// collision checks per second with the share of time spent checking.
// Target (issue 6): the whole stage <= 10 s on the Bunny. Needs COVERPATH_TEST_MESHES.
#include "coverpath/pipeline.h"
#include "bench_support.h"

#include <cstdio>
#include <algorithm>
#include <thread>

int main() {
  const auto dir = coverpath::bench::mesh_dir_or_exit("bench_robot");
  for (const char* name : {"bun_zipper.ply", "prusa_fan_shroud.stl"}) {
    coverpath::PlanOptions options;  // every stage, the default cell
    const coverpath::PlanResult r = coverpath::run_plan(dir / name, options);
    const coverpath::RobotPlan& p = *r.robot;
    std::printf("%s: %zu viewpoints -> %lld reachable, %lld corrected, %lld unrecoverable\n", name,
                p.viewpoints.size(), static_cast<long long>(p.reachable), static_cast<long long>(p.corrected),
                static_cast<long long>(p.unrecoverable));
    std::printf("  execution %.1f s (sequence lower bound %.1f s); transitions %d straight, %d detours (%d OMPL "
                "runs, %.2f s), %d failed\n",
                p.execution_s, p.dp_cost_s, p.transitions_straight, p.transitions_planned, p.transitions_searched,
                p.seconds_search, p.transitions_failed);
    std::printf("  planning %.2f s = configurations %.2f + sequence %.2f + transitions %.2f\n", p.seconds,
                p.seconds_configurations, p.seconds_sequence, p.seconds_transitions);
    std::printf("  %lld collision checks, %.0f checks/s per thread, %.0f %% of the stage's thread time checking\n",
                static_cast<long long>(p.collision_checks), p.collision_checks / p.collision_seconds,
                100.0 * p.collision_seconds / (std::max(1u, std::thread::hardware_concurrency()) * p.seconds));
  }
  return 0;
}
