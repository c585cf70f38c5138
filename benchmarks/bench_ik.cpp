// Inverse kinematics of the example arms (examples/robots): the numeric
// solver on random reachable poses, from random starts and from a seed near
// the answer (a neighbouring viewpoint's solution), beside the UR3e's closed
// form, all on one core. Prints per arm: success share, median and 99th
// percentile time per solve, the share the SQP rescued, and FK(IK(T)) error.
// Targets (issue 18): >= 99.5 % success, median <= 0.2 ms per solve; the URDF
// UR3e's solutions within 1e-9 of the target.
// Then the planner's one-solution calls with and without the SQP rescue.
//   bench_ik [poses per arm, default 5000] [sqp_after_stalls] [dls_iterations]
#include "coverpath/robot/kinematics.h"
#include "coverpath/robot/serial_chain.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
using namespace coverpath;

struct Figures {
  int solved = 0, total = 0, by_sqp = 0;
  std::vector<double> micros;
  double worst_error = 0.0;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

void print(const char* arm, const char* how, const Figures& f) {
  std::printf("%-18s %-26s %7.2f %% %9.1f %9.1f %8.2f %% %10.1e\n", arm, how, 100.0 * f.solved / std::max(f.total, 1),
              percentile(f.micros, 0.5), percentile(f.micros, 0.99), 100.0 * f.by_sqp / std::max(f.solved, 1),
              f.worst_error);
}

double pose_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return std::max((a.translation() - b.translation()).norm(),
                  Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle());
}

}  // namespace

int main(int argc, char** argv) {
  const int poses = argc > 1 ? std::atoi(argv[1]) : 5000;
  const int sqp_after = argc > 2 ? std::atoi(argv[2]) : IkOptions{}.sqp_after_stalls;
  const int dls_iterations = argc > 3 ? std::atoi(argv[3]) : IkOptions{}.dls_iterations;
  const std::filesystem::path dir = std::filesystem::path(COVERPATH_SOURCE_DIR) / "examples" / "robots";
  std::printf("%-18s %-26s %9s %9s %9s %10s %10s\n", "arm", "method", "success", "median_us", "p99_us", "by_sqp",
              "max_err");
  for (const char* file : {"ur3e.urdf", "abb_irb120.urdf", "franka_panda.urdf"}) {
    const SerialChain chain = read_urdf_chain(dir / file);
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Figures random_start, seeded;
    for (int k = 0; k < poses; ++k) {
      JointVector q(chain.dof());
      for (int i = 0; i < chain.dof(); ++i) {
        const ChainJoint& j = chain.joints[static_cast<std::size_t>(i)];
        q[i] = j.lower + unit(rng) * (j.upper - j.lower);
      }
      const Eigen::Isometry3d target = chain_fk(chain, q);
      for (Figures* f : {&random_start, &seeded}) {
        // A neighbouring viewpoint's solution: 0.1 rad off in every joint.
        const std::vector<JointVector> seeds = {(q.array() + 0.1).matrix()};
        IkOptions options;
        options.seed = static_cast<std::uint64_t>(k) + 1;
        options.sqp_after_stalls = sqp_after;
        options.dls_iterations = dls_iterations;
        const auto start = Clock::now();
        const IkResult r = f == &seeded ? solve_ik(chain, target, seeds, options) : solve_ik(chain, target, {}, options);
        f->micros.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
        ++f->total;
        if (r.solutions.empty()) continue;
        ++f->solved;
        f->by_sqp += r.by_sqp;
        f->worst_error = std::max(f->worst_error, pose_error(chain_fk(chain, r.solutions.front()), target));
      }
    }
    print(file, "numeric, random starts", random_start);
    print(file, "numeric, seeded", seeded);
    if (std::string(file) == "ur3e.urdf") {
      // Today's method: the closed form, every branch at once.
      const ArmModel ur = ur_model("ur3e");
      std::mt19937_64 again(42);
      Figures closed;
      for (int k = 0; k < poses; ++k) {
        Joints q(6);
        for (int i = 0; i < 6; ++i) q[i] = ur.lower[i] + unit(again) * (ur.upper[i] - ur.lower[i]);
        const Eigen::Isometry3d target = forward_kinematics(ur, q);
        const auto start = Clock::now();
        const std::vector<Joints> all = inverse_kinematics(ur, target);
        closed.micros.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
        ++closed.total;
        if (all.empty()) continue;
        ++closed.solved;
        for (const Joints& s : all) closed.worst_error = std::max(closed.worst_error, pose_error(forward_kinematics(ur, s), target));
      }
      print(file, "closed form (all branches)", closed);
    }
  }
  // The planner's calls (inverse_kinematics of a URDF arm asking for one
  // solution: 8 starts, home first): with the SQP rescue every 4th stall
  // (before) and damped least squares alone (planner_ik_options, now), on
  // reachable poses and on poses turned 1 rad about a random axis at the
  // flange (often out of the wrist's reach: what the planner's failing calls
  // cost).
  std::printf("\nplanner's one-solution calls (8 starts, home seed first)\n");
  std::printf("%-18s %-27s %9s %9s %9s %9s %11s\n", "arm", "method", "reach_ok", "median_us", "mean_us", "turned_ok",
              "turned_mean");
  for (const char* file : {"ur3e.urdf", "abb_irb120.urdf", "franka_panda.urdf"}) {
    const SerialChain chain = read_urdf_chain(dir / file);
    const JointVector home = 0.5 * (chain.lower() + chain.upper());
    const IkSeedLibrary library(chain);
    for (const int method : {0, 1, 2}) {
      const bool rescue = method == 0, nearest = method == 2;
      IkOptions options = planner_ik_options();
      if (rescue) options.sqp_after_stalls = IkOptions{}.sqp_after_stalls;
      options.max_starts = 8;
      options.dls_iterations = dls_iterations;
      std::mt19937_64 rng(5);
      std::uniform_real_distribution<double> unit(0.0, 1.0), axis(-1.0, 1.0);
      Figures reachable, turned;
      for (int k = 0; k < poses / 5; ++k) {
        JointVector q(chain.dof());
        for (int i = 0; i < chain.dof(); ++i) {
          const ChainJoint& j = chain.joints[static_cast<std::size_t>(i)];
          q[i] = j.lower + unit(rng) * (j.upper - j.lower);
        }
        const Eigen::Isometry3d target = chain_fk(chain, q);
        const Eigen::Vector3d turn_axis = Eigen::Vector3d(axis(rng), axis(rng), axis(rng)).normalized();
        const Eigen::Isometry3d other = target * Eigen::AngleAxisd(1.0, turn_axis);
        for (Figures* f : {&reachable, &turned}) {
          const auto start = Clock::now();
          const Eigen::Isometry3d& goal = f == &reachable ? target : other;
          std::vector<JointVector> seeds = {home};
          if (nearest) {
            for (JointVector& s : library.nearest(goal, options.max_starts - 1)) seeds.push_back(std::move(s));
          }
          const IkResult r = solve_ik(chain, goal, seeds, options);
          f->micros.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
          ++f->total;
          if (!r.solutions.empty()) ++f->solved;
        }
      }
      auto mean = [](const std::vector<double>& v) {
        double sum = 0.0;
        for (const double x : v) sum += x;
        return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
      };
      std::printf("%-18s %-27s %7.2f %% %9.1f %9.1f %7.2f %% %11.1f\n", file,
                  rescue ? "random, DLS + SQP (before)" : nearest ? "nearest seeds, DLS (now)" : "random, DLS only", 100.0 * reachable.solved / std::max(reachable.total, 1),
                  percentile(reachable.micros, 0.5), mean(reachable.micros),
                  100.0 * turned.solved / std::max(turned.total, 1), mean(turned.micros));
    }
  }
  return 0;
}
