#include "coverpath/tour/tsp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

namespace coverpath {
namespace {

CostMatrix euclidean(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::MatrixXd p(n, 2);
  for (int i = 0; i < n; ++i) p.row(i) << u(rng), u(rng);
  CostMatrix d(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) d(i, j) = (p.row(i) - p.row(j)).norm();
  return d;
}

// Exact optimum by Held–Karp dynamic programming (n <= 13).
double optimum(const CostMatrix& d, bool closed, int start = -1) {
  const int n = static_cast<int>(d.rows());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dp((1u << n) * n, inf);
  for (int v = 0; v < n; ++v) {
    if (closed && v != 0) continue;
    if (!closed && start >= 0 && v != start) continue;
    dp[(1u << v) * n + v] = 0.0;
  }
  for (unsigned s = 1; s < (1u << n); ++s)
    for (int v = 0; v < n; ++v) {
      const double cur = dp[s * n + v];
      if (cur == inf || !(s & (1u << v))) continue;
      for (int w = 0; w < n; ++w) {
        if (s & (1u << w)) continue;
        double& nxt = dp[(s | (1u << w)) * n + w];
        nxt = std::min(nxt, cur + d(v, w));
      }
    }
  double best = inf;
  const unsigned full = (1u << n) - 1;
  for (int v = 0; v < n; ++v) best = std::min(best, dp[full * n + v] + (closed ? d(v, 0) : 0.0));
  return best;
}

void expect_permutation(const std::vector<std::int32_t>& order, int n) {
  ASSERT_EQ(static_cast<int>(order.size()), n);
  std::vector<std::int32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < n; ++i) ASSERT_EQ(sorted[i], i);
}

TEST(Tsp, SmallInstancesAreOptimal) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const int n = 4 + static_cast<int>(seed % 9);  // 4 .. 12
    const CostMatrix d = euclidean(n, seed);
    const TspResult closed = solve_tsp(d, {.seed = seed});
    expect_permutation(closed.order, n);
    EXPECT_NEAR(closed.length, tour_length(d, closed.order, true), 1e-12);
    EXPECT_NEAR(closed.length, optimum(d, true), 1e-9) << "n=" << n << " seed=" << seed;
    EXPECT_GE(closed.gap_pct, -1e-9);
    EXPECT_LE(closed.lower_bound, optimum(d, true) + 1e-9);

    const TspResult open = solve_tsp(d, {.closed = false, .seed = seed});
    expect_permutation(open.order, n);
    EXPECT_NEAR(open.length, optimum(d, false), 1e-9) << "open n=" << n;
    EXPECT_GE(open.gap_pct, -1e-9);
    // A bound that means something: positive, and no higher than the optimum.
    EXPECT_GT(open.lower_bound, 0.5 * optimum(d, false)) << "open n=" << n;
    EXPECT_LE(open.lower_bound, optimum(d, false) + 1e-9);

    const TspResult from2 = solve_tsp(d, {.closed = false, .start = 2, .seed = seed});
    EXPECT_EQ(from2.order.front(), 2);
    EXPECT_NEAR(from2.length, optimum(d, false, 2), 1e-9) << "open from 2, n=" << n;
    EXPECT_LE(from2.lower_bound, optimum(d, false, 2) + 1e-9);
    EXPECT_GE(from2.gap_pct, -1e-9);
  }
}

TEST(Tsp, LocalSearchFindsTheOptimumJustAboveTheExactRange) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const CostMatrix d = euclidean(13, seed);  // 13 nodes: the heuristic path
    const TspResult r = solve_tsp(d, {.seed = seed});
    expect_permutation(r.order, 13);
    EXPECT_NEAR(r.length, optimum(d, true), 1e-9) << "seed " << seed;
    EXPECT_GT(r.kicks, 0);
  }
}

TEST(Tsp, LargerInstancesAreCloseToTheBound) {
  const CostMatrix d = euclidean(300, 5);
  const TspResult r = solve_tsp(d, {.time_budget_s = 5.0, .max_kicks = 20000});
  expect_permutation(r.order, 300);
  EXPECT_NEAR(r.length, tour_length(d, r.order, true), 1e-9);
  EXPECT_GT(r.lower_bound, 0.0);
  EXPECT_LE(r.lower_bound, r.length);
  EXPECT_GE(r.gap_pct, 0.0);
  EXPECT_LT(r.gap_pct, 3.0);  // HK bound is within ~1 % of optimal on random Euclidean instances
}

TEST(Tsp, DeterministicForASeed) {
  const CostMatrix d = euclidean(120, 9);
  const TspResult a = solve_tsp(d, {.time_budget_s = 60, .max_kicks = 3000, .seed = 4});
  const TspResult b = solve_tsp(d, {.time_budget_s = 60, .max_kicks = 3000, .seed = 4});
  EXPECT_EQ(a.order, b.order);
  EXPECT_FALSE(a.budget_hit);
}

TEST(Tsp, TrivialSizes) {
  EXPECT_TRUE(solve_tsp(CostMatrix(0, 0)).order.empty());
  CostMatrix one = CostMatrix::Zero(1, 1);
  EXPECT_EQ(solve_tsp(one).order.size(), 1u);
  const CostMatrix three = euclidean(3, 1);
  const TspResult r = solve_tsp(three);
  EXPECT_NEAR(r.length, three(0, 1) + three(1, 2) + three(2, 0), 1e-12);
  const TspResult open = solve_tsp(euclidean(2, 3), {.closed = false});
  EXPECT_EQ(open.order.size(), 2u);
}

}  // namespace
}  // namespace coverpath
