#include "detail/sequence.h"

#include "detail/layered_graph.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

namespace coverpath::detail {

Metric::Metric(const Cell& cell) {
  const int n = cell.robot.dof();
  speed.resize(n), accel.resize(n);
  for (int j = 0; j < n; ++j) {
    speed[j] = cell.robot.max_velocity[j] * cell.speed_scale;
    accel[j] = cell.robot.max_acceleration[j] * cell.speed_scale;
    wraps[j] = cell.robot.upper[j] - cell.robot.lower[j] > 2.0 * M_PI + 1e-9;
  }
}

double Metric::joint_time(int j, double d) const {
  const double v = speed[j], a = accel[j];
  return d >= v * v / a ? d / v + v / a : 2.0 * std::sqrt(d / a);
}

double Metric::slowest(const Joints& d) const {
  // Short moves (every joint below its speed limit) take 2·sqrt(d/a), so
  // the slowest joint is the one with the largest d/a: one square root.
  double ratio = 0.0;
  bool short_move = true;
  for (Eigen::Index j = 0; j < d.size(); ++j) {
    short_move = short_move && d[j] < speed[j] * speed[j] / accel[j];
    ratio = std::max(ratio, d[j] / accel[j]);
  }
  if (short_move) return 2.0 * std::sqrt(ratio);
  double worst = 0.0;
  for (Eigen::Index j = 0; j < d.size(); ++j) worst = std::max(worst, joint_time(static_cast<int>(j), d[j]));
  return worst;
}

double Metric::operator()(const Joints& a, const Joints& b) const {
  Joints d = (b - a).cwiseAbs();
  for (Eigen::Index j = 0; j < d.size(); ++j) {
    if (!wraps[j] || d[j] <= M_PI) continue;  // another way round is shorter only past half a turn
    const double rest = std::fmod(d[j], 2.0 * M_PI);  // the range spans up to two turns: d up to 4π
    d[j] = std::min(rest, 2.0 * M_PI - rest);
  }
  return slowest(d);
}

double Metric::exact(const Joints& a, const Joints& b) const { return slowest((b - a).cwiseAbs()); }

Joints nearest_equivalent(const ArmModel& robot, const Metric& metric, const Joints& from, const Joints& q) {
  // Quickest, and among equally quick ones (the slowest joint decides) the
  // least total turning: a joint that does not decide the time still takes
  // the short way, not a full turn (joint 6, held by the free roll, stays put).
  Joints best = q;
  double best_cost = std::numeric_limits<double>::infinity(), best_turn = best_cost;
  for (const Joints& e : limit_equivalents(robot, q)) {
    const double c = metric.exact(from, e), turn = (e - from).cwiseAbs().sum();
    if (c < best_cost || (c == best_cost && turn < best_turn)) {
      best_cost = c;
      best_turn = turn;
      best = e;
    }
  }
  return best;
}

Sequence sequence_configurations(const Cell& cell, const std::vector<std::int32_t>& kept,
                                 const std::vector<std::vector<Node>>& nodes, bool closed) {
  const Metric metric(cell);
  const std::size_t n = kept.size();
  LayeredGraph graph;
  graph.sizes.resize(n);
  graph.home.resize(n);
  graph.step.resize(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t k) {
    const auto& here = nodes[static_cast<std::size_t>(kept[k])];
    const auto& next = nodes[static_cast<std::size_t>(kept[(k + 1) % n])];
    graph.sizes[k] = static_cast<std::int32_t>(here.size());
    for (const Node& a : here) graph.home[k].push_back(metric(cell.home, a.q));
    graph.step[k].reserve(here.size() * next.size());
    for (const Node& a : here)
      for (const Node& b : next) graph.step[k].push_back(metric(a.q, b.q));
  });
  const Route route = n == 0 ? Route{} : closed ? best_cycle(graph) : best_path(graph);
  std::vector<std::int32_t> order, node;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t layer = (static_cast<std::size_t>(route.first_layer) + k) % n;
    order.push_back(kept[layer]);
    node.push_back(route.node[layer]);
  }
  return unwrapped_sequence(cell, order, node, nodes, route.cost);
}

Sequence unwrapped_sequence(const Cell& cell, const std::vector<std::int32_t>& order,
                            const std::vector<std::int32_t>& node, const std::vector<std::vector<Node>>& nodes,
                            double cost) {
  const Metric metric(cell);
  Sequence out;
  out.cost = cost;
  out.order = order;
  out.node = node;
  Joints previous = cell.home;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Node& chosen = nodes[static_cast<std::size_t>(order[k])][static_cast<std::size_t>(node[k])];
    const Joints q = nearest_equivalent(cell.robot, metric, previous, chosen.q);
    out.configs.push_back(q);
    out.thetas.push_back(chosen.theta);
    previous = q;
  }
  return out;
}

}  // namespace coverpath::detail
