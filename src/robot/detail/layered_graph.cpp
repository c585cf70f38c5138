#include "layered_graph.h"

#include <algorithm>
#include <limits>

namespace coverpath::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double edge(const LayeredGraph& g, std::size_t k, std::int32_t a, std::int32_t b) {
  const std::size_t next = (k + 1) % g.sizes.size();
  return g.step[k][static_cast<std::size_t>(a) * static_cast<std::size_t>(g.sizes[next]) + static_cast<std::size_t>(b)];
}

}  // namespace

Route best_path(const LayeredGraph& g) {
  Route route;
  const std::size_t n = g.sizes.size();
  if (n == 0) return route;
  std::vector<std::vector<std::int32_t>> back(n);
  std::vector<double> dist(g.home[0]);
  for (std::size_t k = 1; k < n; ++k) {
    std::vector<double> next(static_cast<std::size_t>(g.sizes[k]), kInf);
    back[k].assign(next.size(), -1);
    for (std::int32_t a = 0; a < g.sizes[k - 1]; ++a)
      for (std::int32_t b = 0; b < g.sizes[k]; ++b) {
        const double c = dist[a] + edge(g, k - 1, a, b);
        if (c < next[b]) {
          next[b] = c;
          back[k][b] = a;
        }
      }
    dist = std::move(next);
  }
  std::int32_t best = 0;
  route.cost = kInf;
  for (std::int32_t b = 0; b < g.sizes[n - 1]; ++b) {
    if (dist[b] + g.home[n - 1][b] < route.cost) {
      route.cost = dist[b] + g.home[n - 1][b];
      best = b;
    }
  }
  route.node.assign(n, 0);
  for (std::size_t k = n; k-- > 0;) {
    route.node[k] = best;
    if (k > 0) best = back[k][best];
  }
  return route;
}

Route best_cycle(const LayeredGraph& g) {
  const std::size_t n = g.sizes.size();
  if (n <= 1) return best_path(g);
  // Anchor the cycle at its smallest layer: one DP per anchor node, each over
  // (node, home visited yet) states.
  const std::size_t anchor = static_cast<std::size_t>(std::min_element(g.sizes.begin(), g.sizes.end()) - g.sizes.begin());
  auto layer = [&](std::size_t i) { return (anchor + i) % n; };  // i-th layer after the anchor
  Route best;
  best.cost = kInf;
  struct Back {
    std::int32_t pred = -1;
    bool from_visited = false;  // predecessor state had visited home
  };
  for (std::int32_t a0 = 0; a0 < g.sizes[anchor]; ++a0) {
    // unvisited[b], visited[b]: cheapest way from the anchor node to node b of
    // layer(i), before or after the detour to home.
    std::vector<std::vector<Back>> back_u(n), back_v(n);
    std::vector<double> unvisited(1, 0.0), visited(1, kInf);
    std::vector<std::int32_t> prev_nodes{a0};
    for (std::size_t i = 1; i < n; ++i) {
      const std::size_t k = layer(i), p = layer(i - 1);
      const std::int32_t m = g.sizes[k];
      std::vector<double> u(m, kInf), v(m, kInf);
      back_u[i].assign(m, {});
      back_v[i].assign(m, {});
      // The detour to home on this edge: best unvisited predecessor + its way home.
      double via = kInf;
      std::int32_t via_pred = -1;
      for (std::size_t x = 0; x < prev_nodes.size(); ++x) {
        const double c = unvisited[x] + g.home[p][prev_nodes[x]];
        if (c < via) {
          via = c;
          via_pred = static_cast<std::int32_t>(x);
        }
      }
      for (std::int32_t b = 0; b < m; ++b) {
        for (std::size_t x = 0; x < prev_nodes.size(); ++x) {
          const double e = edge(g, p, prev_nodes[x], b);
          if (unvisited[x] + e < u[b]) {
            u[b] = unvisited[x] + e;
            back_u[i][b] = {static_cast<std::int32_t>(x), false};
          }
          if (visited[x] + e < v[b]) {
            v[b] = visited[x] + e;
            back_v[i][b] = {static_cast<std::int32_t>(x), true};
          }
        }
        if (via + g.home[k][b] < v[b]) {
          v[b] = via + g.home[k][b];
          back_v[i][b] = {via_pred, false};
        }
      }
      unvisited = std::move(u);
      visited = std::move(v);
      prev_nodes.resize(static_cast<std::size_t>(m));
      for (std::int32_t b = 0; b < m; ++b) prev_nodes[b] = b;
    }
    // Close back to the anchor node, directly or by way of home.
    const std::size_t last = layer(n - 1);
    double cost = kInf;
    std::int32_t end = -1;
    bool end_visited = false;
    for (std::int32_t b = 0; b < g.sizes[last]; ++b) {
      const double direct = visited[b] + edge(g, last, b, a0);
      const double detour = unvisited[b] + g.home[last][b] + g.home[anchor][a0];
      if (direct < cost) cost = direct, end = b, end_visited = true;
      if (detour < cost) cost = detour, end = b, end_visited = false;
    }
    if (!(cost < best.cost)) continue;
    best.cost = cost;
    best.node.assign(n, 0);
    best.node[anchor] = a0;
    // Walk back; the step where the state turns from visited to unvisited is the detour.
    std::size_t detour_after = end_visited ? n : n - 1;  // i of the layer home follows (n - 1: on the closing edge)
    std::int32_t b = end;
    bool is_visited = end_visited;
    for (std::size_t i = n - 1; i >= 1; --i) {
      best.node[layer(i)] = b;
      const Back bk = is_visited ? back_v[i][b] : back_u[i][b];
      if (is_visited && !bk.from_visited) detour_after = i - 1;
      is_visited = bk.from_visited;
      b = bk.pred;
    }
    best.first_layer = static_cast<std::int32_t>(layer((detour_after + 1) % n));
  }
  return best;
}

}  // namespace coverpath::detail
