#include "coverpath/robot/robot_plan.h"

#include "detail/joint_planner.h"
#include "detail/sequence.h"
#include "detail/transitions.h"

#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <numeric>
#include <optional>
#include <tuple>

namespace coverpath {
namespace {

// The configuration of the same IK branch with the TCP backed off along the
// tool axis by `distance_m` (none when that pose is out of reach).
std::optional<Joints> retract(const Cell& cell, const Joints& q, double distance_m) {
  const Eigen::Isometry3d flange = forward_kinematics(cell.robot, q) * Eigen::Translation3d(0.0, 0.0, -distance_m);
  std::optional<Joints> best;
  double best_d = 0.5;  // radians on the worst joint: more is another branch
  // A numeric arm's solution nearest q is found from q itself.
  const int wanted = cell.robot.numeric() ? 1 : 8;
  for (const Joints& s : inverse_kinematics(cell.robot, flange, q[cell.robot.roll_joint()], std::span<const Joints>(&q, 1), wanted)) {
    for (const Joints& e : limit_equivalents(cell.robot, s)) {
      const double d = (e - q).cwiseAbs().maxCoeff();
      if (d < best_d) {
        best_d = d;
        best = e;
      }
    }
  }
  return best;
}

// The transitions that need no search: straight, retract-cross-approach, or
// by way of home. Deterministic and thread-safe; found = false when all are blocked.
Transition quick_transition(const CollisionChecker& checker, const Cell& cell, const Joints& a, const Joints& b) {
  Transition out;
  auto chain_free = [&](const std::vector<Joints>& w) {
    for (std::size_t k = 1; k < w.size(); ++k)
      if (!checker.motion_free(w[k - 1], w[k])) return false;
    return true;
  };
  if (checker.motion_free(a, b)) {
    out.found = true;
    out.waypoints = {a, b};
    return out;
  }
  // The standoff is relaxed between viewpoints: back off along the tool
  // axis (3 cm, then 8 cm: the shorter the quicker), cross over, and
  // approach again; or pass by home. Cheap to test, and what an operator
  // would program; OMPL only when all are blocked.
  const std::optional<Joints> near_a = retract(cell, a, 0.03), near_b = retract(cell, b, 0.03);
  const std::optional<Joints> ra = retract(cell, a, 0.08), rb = retract(cell, b, 0.08);
  std::vector<std::vector<Joints>> tries;
  if (near_a && near_b) tries.push_back({a, *near_a, *near_b, b});
  if (ra && rb) tries.push_back({a, *ra, *rb, b});
  tries.push_back({a, ra.value_or(a), cell.home, rb.value_or(b), b});
  for (auto& w : tries) {
    w.erase(std::unique(w.begin(), w.end(), [](const Joints& x, const Joints& y) { return (x - y).cwiseAbs().maxCoeff() < 1e-12; }),
            w.end());
    if (chain_free(w)) {
      out.found = true;
      out.planned = true;
      out.waypoints = std::move(w);
      return out;
    }
  }
  return out;
}

// Adds a leg's OMPL search, if it ran one, to the counts; 1 if it did.
int count_search(const Transition& tr, TransitionCounts& counts) {
  if (!tr.searched) return 0;
  ++counts.searched;
  counts.time_limited += tr.time_limited;
  counts.search_seconds += tr.search_seconds;
  return 1;
}

}  // namespace

Transition searched_transition(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                               const Joints& a, const Joints& b, std::uint64_t seed) {
  Transition out;
  out.planned = true;
  out.searched = true;
  detail::JointPlan p = detail::plan_joint_motion(checker, cell.robot, a, b, options.check_step_rad,
                                                  options.planner_range_rad, options.planner_checks,
                                                  options.planner_time_s, seed);
  out.found = p.solved;
  out.search_seconds = p.seconds;
  out.time_limited = p.time_limited;
  out.waypoints = std::move(p.waypoints);
  return out;
}

Transition plan_transition(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                           const Joints& a, const Joints& b) {
  Transition out = quick_transition(checker, cell, a, b);
  return out.found ? out : searched_transition(checker, cell, options, a, b, options.seed);
}

namespace detail {

std::vector<std::int32_t> insert_viewpoints(const CollisionChecker& checker, const Cell& cell,
                                            const std::vector<std::vector<Node>>& nodes,
                                            const std::vector<std::int32_t>& which, Legs& out,
                                            const InsertionSearch* search) {
  constexpr std::size_t kTries = 8, kSearchedTries = 3, kRanked = 64;
  const Metric metric(cell);
  // Leg j runs from `from(j)` to `to(j)`; the last leg exists only when the program returns home.
  auto from = [&](std::size_t j) -> const Joints& { return j == 0 ? cell.home : out.configs[j - 1]; };
  auto to = [&](std::size_t j) -> const Joints& { return j < out.order.size() ? out.configs[j] : cell.home; };
  struct Try {
    double detour;
    std::size_t leg;
    std::int32_t node;
  };
  auto cheaper = [](const Try& a, const Try& b) {
    return a.detour != b.detour ? a.detour < b.detour : std::tie(a.leg, a.node) < std::tie(b.leg, b.node);
  };
  std::vector<std::int32_t> left;
  for (const std::int32_t c : which) {
    const std::vector<Node>& valid = nodes[static_cast<std::size_t>(c)];
    // Ranked by the time metric the short way round (no unwrapping: cheap
    // over every leg and configuration); the few tried are unwrapped.
    std::vector<Try> tries;
    tries.reserve(out.waypoints.size() * valid.size());
    for (std::size_t j = 0; j < out.waypoints.size(); ++j) {
      const double direct = metric(from(j), to(j));
      for (std::size_t n = 0; n < valid.size(); ++n) {
        tries.push_back({metric(from(j), valid[n].q) + metric(valid[n].q, to(j)) - direct, j, static_cast<std::int32_t>(n)});
      }
    }
    const std::size_t ranked = std::min(kRanked, tries.size());
    std::partial_sort(tries.begin(), tries.begin() + static_cast<std::ptrdiff_t>(ranked), tries.end(), cheaper);
    tries.resize(ranked);
    // The best of those, unwrapped, by the time the joints really take.
    std::vector<Joints> unwrapped(ranked);
    for (std::size_t t = 0; t < ranked; ++t) {
      Try& x = tries[t];
      unwrapped[t] = nearest_equivalent(cell.robot, metric, from(x.leg), valid[static_cast<std::size_t>(x.node)].q);
      x.detour = metric.exact(from(x.leg), unwrapped[t]) + metric.exact(unwrapped[t], to(x.leg)) -
                 metric.exact(from(x.leg), to(x.leg));
    }
    std::vector<std::size_t> by_time(ranked);
    std::iota(by_time.begin(), by_time.end(), std::size_t{0});
    std::sort(by_time.begin(), by_time.end(), [&](std::size_t a, std::size_t b) { return cheaper(tries[a], tries[b]); });
    const std::size_t tries_here = search ? std::min<std::size_t>(kSearchedTries, static_cast<std::size_t>(std::max(0, search->budget / 2)))
                                          : kTries;
    if (by_time.size() > tries_here) by_time.resize(tries_here);
    // Each try's two legs: the quick transitions, or with `search` an OMPL
    // search where they are blocked (every try at once, seeded by its rank).
    std::vector<std::pair<Transition, Transition>> joined(by_time.size());
    auto join = [&](std::size_t r) {
      const Try& x = tries[by_time[r]];
      const Joints& q = unwrapped[by_time[r]];
      auto leg = [&](const Joints& a, const Joints& b, std::uint64_t salt) {
        Transition tr = quick_transition(checker, cell, a, b);
        if (!tr.found && search) tr = searched_transition(checker, cell, search->options, a, b, search->seed + 2 * r + salt);
        return tr;
      };
      joined[r].first = leg(from(x.leg), q, 0);
      if (joined[r].first.found) joined[r].second = leg(q, to(x.leg), 1);
    };
    if (search) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, by_time.size(), 1), [&](const auto& range) {
        for (std::size_t r = range.begin(); r != range.end(); ++r) join(r);
      }, tbb::simple_partitioner());
      for (const auto& [in, onward] : joined) {
        for (const Transition* tr : {&in, &onward}) search->budget -= count_search(*tr, out.counts);
      }
    }
    bool placed = false;
    for (std::size_t r = 0; r < by_time.size(); ++r) {
      if (!search) join(r);  // sequential: the first that joins ends the tries
      auto& [in, onward] = joined[r];
      if (!in.found || !onward.found) continue;
      const Try& x = tries[by_time[r]];
      const Joints& q = unwrapped[by_time[r]];
      for (Transition* tr : {&in, &onward}) ++(tr->planned ? out.counts.planned : out.counts.straight);
      // The leg it replaces: only a straight move has no waypoint between its ends.
      --(out.waypoints[x.leg].size() > 2 ? out.counts.planned : out.counts.straight);
      const auto at = static_cast<std::ptrdiff_t>(x.leg);
      out.waypoints[x.leg] = std::move(onward.waypoints);
      out.waypoints.insert(out.waypoints.begin() + at, std::move(in.waypoints));
      out.order.insert(out.order.begin() + at, c);
      out.configs.insert(out.configs.begin() + at, q);
      out.node.insert(out.node.begin() + at, x.node);
      placed = true;
      break;
    }
    if (!placed) left.push_back(c);
  }
  return left;
}

double leg_seconds(const CollisionChecker& checker, const Cell& cell, const Joints& a, const Joints& b) {
  const Metric metric(cell);
  const Joints to = nearest_equivalent(cell.robot, metric, a, b);
  if (checker.motion_free(a, to)) return LegPrices::kFree;
  const Transition tr = quick_transition(checker, cell, a, to);
  if (!tr.found) return metric(a, cell.home) + metric(cell.home, to) + kSearchPenaltyS;
  const Joints speed = cell.robot.max_velocity * cell.speed_scale, accel = cell.robot.max_acceleration * cell.speed_scale;
  double seconds = 0.0;
  for (std::size_t w = 1; w < tr.waypoints.size(); ++w)
    seconds += time_move(tr.waypoints[w - 1], tr.waypoints[w], speed, accel, 0.0).duration_s;
  return seconds;
}

std::int32_t price_legs(const CollisionChecker& checker, const Cell& cell, const Sequence& sequence, LegPrices& prices) {
  const std::size_t n = sequence.order.size();
  if (n == 0) return 0;
  struct Leg {
    std::uint64_t key;
    const Joints *a, *b;
    double seconds = -1.0;
  };
  std::vector<Leg> legs;
  for (std::size_t k = 0; k <= n; ++k) {
    const std::int32_t ca = k == 0 ? -1 : sequence.order[k - 1], cb = k == n ? -1 : sequence.order[k];
    const std::int32_t na = k == 0 ? 0 : sequence.node[k - 1], nb = k == n ? 0 : sequence.node[k];
    const std::uint64_t key = LegPrices::key(ca, na, cb, nb);
    if (const auto it = prices.seconds.find(key); it != prices.seconds.end() && it->second != LegPrices::kBlocked) continue;
    legs.push_back({key, k == 0 ? &cell.home : &sequence.configs[k - 1], k == n ? &cell.home : &sequence.configs[k]});
  }
  tbb::parallel_for(std::size_t{0}, legs.size(), [&](std::size_t i) {
    legs[i].seconds = leg_seconds(checker, cell, *legs[i].a, *legs[i].b);
  });
  std::int32_t blocked = 0;
  for (const Leg& leg : legs) {
    prices.record(leg.key, leg.seconds);
    blocked += leg.seconds >= 0.0;
  }
  return blocked;
}

Legs connect_legs(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                  const Sequence& sequence, const std::vector<std::vector<Node>>& nodes,
                  const std::function<void(double)>& progress) {
  const std::vector<std::int32_t>& order = sequence.order;
  const std::vector<Joints>& configs = sequence.configs;
  Legs out;
  // The legs of the planned order, in parallel: the quick transitions, then
  // OMPL for the blocked ones (each search seeded by its leg, so the result
  // does not depend on the threads). A viewpoint dropped later changes the
  // legs around it; those are planned on the spot.
  std::vector<Transition> planned(order.size() + 1);
  auto leg_end = [&](std::size_t k, bool from) -> const Joints& {
    if (from) return k == 0 ? cell.home : configs[k - 1];
    return k == order.size() ? cell.home : configs[k];
  };
  tbb::parallel_for(std::size_t{0}, planned.size(), [&](std::size_t k) {
    planned[k] = quick_transition(checker, cell, leg_end(k, true), leg_end(k, false));
  });
  // The searches vary a thousandfold in cost and come in runs (a hard corner
  // of the part), so they go to the threads one at a time.
  std::vector<std::size_t> blocked;
  for (std::size_t k = 0; k < planned.size(); ++k)
    if (!planned[k].found) blocked.push_back(k);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocked.size(), 1), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const std::size_t k = blocked[i];
      planned[k] = searched_transition(checker, cell, options, leg_end(k, true), leg_end(k, false), options.seed + k);
    }
  }, tbb::simple_partitioner());
  // The planned legs that were found join the configurations into chains,
  // each in one connected piece of the free joint space. After a drop, a
  // search that fails into a chain marks the whole chain out of the arm's
  // reach from where it is: the rest of that chain gets the quick
  // transitions only (a pocket of the part's far side cost a search per
  // viewpoint). A configuration that the searches could neither reach from
  // its planned predecessor nor leave for its successor is such a chain from
  // the start.
  std::vector<std::size_t> chain(order.size(), 0);
  std::vector<char> chain_cut_off;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k == 0 || !planned[k].found) {
      const bool isolated = planned[k].searched && !planned[k].found && planned[k + 1].searched && !planned[k + 1].found;
      chain_cut_off.push_back(isolated ? 1 : 0);
    }
    chain[k] = chain_cut_off.size() - 1;
  }
  bool on_plan = true;  // `at` is the planned predecessor (no viewpoint dropped since)
  // Searches that fail in a row after a drop mean the arm is stuck where it
  // is (or the rest lies in a pocket of its own): past this many, the rest
  // gets the quick transitions only, and the plan says so.
  constexpr int kFailedSearchesInARow = 8;
  int failed_in_a_row = 0;
  auto connect = [&](std::size_t k, const Joints& a, const Joints& b) -> Transition {
    Transition tr;
    if (on_plan) {
      tr = std::move(planned[k]);
    } else {
      tr = quick_transition(checker, cell, a, b);
      const bool cut_off = k < order.size() && chain_cut_off[chain[k]];
      if (!tr.found && failed_in_a_row < kFailedSearchesInARow && !cut_off) {
        tr = searched_transition(checker, cell, options, a, b, options.seed + 1000003 * (k + 1));
        if (!tr.found && k < order.size()) chain_cut_off[chain[k]] = 1;
        failed_in_a_row = tr.found ? 0 : failed_in_a_row + 1;
        out.gave_up_searching = failed_in_a_row == kFailedSearchesInARow;
      }
    }
    if (tr.found) failed_in_a_row = 0;
    count_search(tr, out.counts);
    return tr;
  };
  auto keep = [&](Transition& tr) {
    ++(tr.planned ? out.counts.planned : out.counts.straight);
    out.waypoints.push_back(std::move(tr.waypoints));
  };
  // A viewpoint whose chosen configuration no leg reaches may still be
  // reached in another of its valid configurations (another IK branch or
  // rotation about the ray, often on the near side of the part): the few
  // quickest from where the arm is, by the quick transitions only.
  const Metric metric(cell);
  constexpr std::size_t kAlternatives = 6;
  auto other_configuration = [&](std::size_t k, const Joints& from) -> std::pair<std::int32_t, Transition> {
    const std::vector<Node>& valid = nodes[static_cast<std::size_t>(order[k])];
    std::vector<std::pair<double, std::int32_t>> by_time;
    std::vector<Joints> unwrapped(valid.size());
    for (std::size_t n = 0; n < valid.size(); ++n) {
      unwrapped[n] = nearest_equivalent(cell.robot, metric, from, valid[n].q);
      if ((unwrapped[n] - configs[k]).cwiseAbs().maxCoeff() < 1e-9) continue;  // the one that failed
      by_time.emplace_back(metric.exact(from, unwrapped[n]), static_cast<std::int32_t>(n));
    }
    std::sort(by_time.begin(), by_time.end());
    if (by_time.size() > kAlternatives) by_time.resize(kAlternatives);
    for (const auto& [t, n] : by_time) {
      Transition tr = quick_transition(checker, cell, from, unwrapped[static_cast<std::size_t>(n)]);
      if (tr.found) return {n, std::move(tr)};
    }
    return {-1, Transition{}};
  };
  Joints at = cell.home;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (Transition tr = connect(k, at, configs[k]); tr.found) {
      keep(tr);
      out.order.push_back(order[k]);
      out.node.push_back(-1);
      out.configs.push_back(configs[k]);
      at = configs[k];
      on_plan = true;
    } else if (auto [n, other] = other_configuration(k, at); n >= 0) {
      at = other.waypoints.back();
      keep(other);
      out.order.push_back(order[k]);
      out.node.push_back(n);
      out.configs.push_back(at);
      ++out.counts.other_configuration;
      failed_in_a_row = 0;
      on_plan = false;  // the next leg starts elsewhere than planned
    } else {
      ++out.counts.failed;
      on_plan = false;
      out.dropped.push_back(order[k]);
    }
    if (progress) progress(static_cast<double>(k + 1) / static_cast<double>(order.size() + 1));
  }
  Transition last = connect(order.size(), at, cell.home);
  out.back_home = last.found;
  if (last.found) {
    keep(last);
  } else {
    ++out.counts.failed;
  }
  // Each viewpoint dropped on the way, tried again elsewhere in the program.
  std::vector<std::int32_t> left = insert_viewpoints(checker, cell, nodes, out.dropped, out);
  const auto placed = static_cast<std::int32_t>(out.dropped.size() - left.size());
  out.counts.reinserted += placed;
  out.counts.failed -= placed;
  out.dropped = std::move(left);
  if (progress) progress(1.0);
  return out;
}

}  // namespace detail
}  // namespace coverpath
