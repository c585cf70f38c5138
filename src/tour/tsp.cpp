#include "coverpath/tour/tsp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include <tbb/parallel_for.h>

namespace coverpath {
namespace {

using Clock = std::chrono::steady_clock;

// A closed tour as an array with positions, and the local search moves on it.
class Tour {
 public:
  Tour(const CostMatrix& d, std::vector<std::int32_t> order) : d_(d), t_(std::move(order)), pos_(t_.size()) {
    for (std::size_t i = 0; i < t_.size(); ++i) pos_[t_[i]] = static_cast<std::int32_t>(i);
  }
  std::int32_t n() const { return static_cast<std::int32_t>(t_.size()); }
  // Next and previous without a division: the search asks for them millions of times.
  std::int32_t next(std::int32_t v) const {
    const std::int32_t i = pos_[v] + 1;
    return t_[i == n() ? 0 : i];
  }
  std::int32_t prev(std::int32_t v) const {
    const std::int32_t i = pos_[v];
    return t_[i == 0 ? n() - 1 : i - 1];
  }
  double c(std::int32_t a, std::int32_t b) const { return d_(a, b); }
  const std::vector<std::int32_t>& order() const { return t_; }

  // Reverses the path from node a to node b (following next), choosing the
  // shorter of that path and its complement (same resulting cycle).
  void reverse(std::int32_t a, std::int32_t b) {
    std::int32_t i = pos_[a], j = pos_[b];
    std::int32_t len = ((j - i) % n() + n()) % n() + 1;
    if (2 * len > n()) {  // reverse the complement instead: next(b) .. prev(a)
      const std::int32_t ni = (j + 1) % n(), nj = (i - 1 + n()) % n();
      i = ni;
      j = nj;
      len = n() - len;
    }
    for (std::int32_t k = 0, p = i, q = j; k < len / 2; ++k) {
      std::swap(t_[p], t_[q]);
      pos_[t_[p]] = p;
      pos_[t_[q]] = q;
      p = p + 1 == n() ? 0 : p + 1;
      q = q == 0 ? n() - 1 : q - 1;
    }
  }

  // Moves the segment s..e (following next) between c and next(c), reversed
  // when `flip`. Done as three reversals.
  void move_segment(std::int32_t s, std::int32_t e, std::int32_t c, bool flip) {
    std::vector<std::int32_t> seg;
    for (std::int32_t v = s;; v = next(v)) {
      seg.push_back(v);
      if (v == e) break;
    }
    if (flip) std::reverse(seg.begin(), seg.end());
    std::vector<std::int32_t> rest;
    rest.reserve(t_.size());
    for (std::int32_t v = next(e); v != s; v = next(v)) {
      rest.push_back(v);
      if (v == c) rest.insert(rest.end(), seg.begin(), seg.end());
    }
    t_ = std::move(rest);
    for (std::size_t i = 0; i < t_.size(); ++i) pos_[t_[i]] = static_cast<std::int32_t>(i);
  }

 private:
  const CostMatrix& d_;
  std::vector<std::int32_t> t_;
  std::vector<std::int32_t> pos_;
};

constexpr double kEps = 1e-12;

// 2-opt and Or-opt with neighbour lists and don't-look bits, to a local optimum.
void local_search(Tour& tour, const std::vector<std::vector<std::int32_t>>& near, std::vector<char>& dont_look,
                  std::vector<std::int32_t>& queue) {
  const std::int32_t n = tour.n();
  if (n < 5) return;
  while (!queue.empty()) {
    const std::int32_t a = queue.back();
    queue.pop_back();
    dont_look[a] = 1;
    bool improved = false;
    // 2-opt, both tour directions around a.
    for (int dir = 0; dir < 2 && !improved; ++dir) {
      const std::int32_t b = dir == 0 ? tour.next(a) : tour.prev(a);
      const double ab = tour.c(a, b);
      for (const std::int32_t c : near[a]) {
        const double ac = tour.c(a, c);
        if (ac >= ab - kEps) break;
        const std::int32_t d = dir == 0 ? tour.next(c) : tour.prev(c);
        if (c == b || d == a) continue;
        const double delta = ac + tour.c(b, d) - ab - tour.c(c, d);
        if (delta < -kEps) {
          if (dir == 0) tour.reverse(b, c);
          else tour.reverse(c, b);
          for (const std::int32_t v : {a, b, c, d}) {
            if (dont_look[v]) {
              dont_look[v] = 0;
              queue.push_back(v);
            }
          }
          improved = true;
          break;
        }
      }
    }
    if (improved) continue;
    // Or-opt: move a segment starting at a (1 to 3 nodes) next to a neighbour.
    for (int len = 1; len <= 3 && !improved && len + 2 < n; ++len) {
      std::int32_t e = a;
      for (int k = 1; k < len; ++k) e = tour.next(e);
      const std::int32_t p = tour.prev(a), q = tour.next(e);
      const double removed = tour.c(p, a) + tour.c(e, q) - tour.c(p, q);
      for (const std::int32_t end : {a, e}) {
        for (const std::int32_t c : near[end]) {
          if (tour.c(end, c) >= removed - kEps) break;
          // c must lie outside the segment.
          bool inside = false;
          for (std::int32_t v = a;; v = tour.next(v)) {
            if (v == c) inside = true;
            if (v == e || inside) break;
          }
          if (inside) continue;
          for (const std::int32_t c2 : {tour.next(c), tour.prev(c)}) {
            // Insert between c and c2, with `end` touching c.
            bool c2_inside = false;
            for (std::int32_t v = a;; v = tour.next(v)) {
              if (v == c2) c2_inside = true;
              if (v == e || c2_inside) break;
            }
            if (c2_inside) continue;
            const std::int32_t other = end == a ? e : a;
            const double added = tour.c(c, end) + tour.c(other, c2) - tour.c(c, c2);
            if (added - removed < -kEps) {
              const std::int32_t left = c2 == tour.next(c) ? c : c2;  // insert after `left`
              // After `left` comes the end touching `left`.
              const bool left_is_c = left == c;
              const std::int32_t first = left_is_c ? end : other;
              tour.move_segment(a, e, left, first != a);
              for (const std::int32_t v : {a, e, p, q, c, c2}) {
                if (dont_look[v]) {
                  dont_look[v] = 0;
                  queue.push_back(v);
                }
              }
              improved = true;
              break;
            }
          }
          if (improved) break;
        }
        if (improved) break;
      }
    }
    if (improved && dont_look[a]) {
      dont_look[a] = 0;
      queue.push_back(a);
    }
  }
}

// Greedy edge matching: shortest edges first, no node of degree 3, no early cycle.
std::vector<std::int32_t> greedy_tour(const CostMatrix& d, const std::vector<std::vector<std::int32_t>>& near) {
  const auto n = static_cast<std::int32_t>(d.rows());
  std::vector<std::tuple<double, std::int32_t, std::int32_t>> edges;
  for (std::int32_t a = 0; a < n; ++a)
    for (const std::int32_t b : near[a])
      if (a < b) edges.emplace_back(d(a, b), a, b);
  std::sort(edges.begin(), edges.end());
  std::vector<std::int32_t> degree(n, 0), parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<std::vector<std::int32_t>> adj(n);
  std::int32_t added = 0;
  for (const auto& [w, a, b] : edges) {
    if (degree[a] >= 2 || degree[b] >= 2 || find(a) == find(b)) continue;
    parent[find(a)] = find(b);
    adj[a].push_back(b);
    adj[b].push_back(a);
    ++degree[a];
    ++degree[b];
    if (++added == n - 1) break;
  }
  // Join the fragments (paths) by nearest free endpoints.
  std::vector<char> used(n, 0);
  std::vector<std::int32_t> order;
  order.reserve(n);
  std::int32_t cur = 0;
  for (std::int32_t v = 0; v < n; ++v) {
    if (degree[v] < 2) {
      cur = v;
      break;
    }
  }
  while (static_cast<std::int32_t>(order.size()) < n) {
    // Walk the fragment from cur.
    std::int32_t prev = -1;
    for (std::int32_t v = cur; v >= 0;) {
      used[v] = 1;
      order.push_back(v);
      std::int32_t nxt = -1;
      for (const std::int32_t w : adj[v]) {
        if (w != prev && !used[w]) nxt = w;
      }
      prev = v;
      v = nxt;
    }
    if (static_cast<std::int32_t>(order.size()) == n) break;
    // Next fragment: the nearest unused endpoint (or any unused node).
    const std::int32_t last = order.back();
    double best = std::numeric_limits<double>::infinity();
    std::int32_t pick = -1;
    for (std::int32_t v = 0; v < n; ++v) {
      if (used[v] || degree[v] >= 2) continue;
      if (d(last, v) < best) {
        best = d(last, v);
        pick = v;
      }
    }
    if (pick < 0) {
      for (std::int32_t v = 0; v < n && pick < 0; ++v)
        if (!used[v]) pick = v;
    }
    cur = pick;
  }
  return order;
}

std::vector<std::vector<std::int32_t>> neighbour_lists(const CostMatrix& d, std::int32_t k) {
  const auto n = static_cast<std::int32_t>(d.rows());
  std::vector<std::vector<std::int32_t>> near(n);
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, n, 16), [&](const auto& range) {
  std::vector<std::int32_t> idx(n);
  for (std::int32_t a = range.begin(); a != range.end(); ++a) {
    std::iota(idx.begin(), idx.end(), 0);
    const std::int32_t kk = std::min(k, n - 1);
    // d(x, a): column a is contiguous (the matrix is symmetric).
    std::partial_sort(idx.begin(), idx.begin() + std::min(n, kk + 1), idx.end(), [&](std::int32_t x, std::int32_t y) {
      return d(x, a) < d(y, a) || (d(x, a) == d(y, a) && x < y);
    });
    for (std::int32_t i = 0; i < std::min(n, kk + 1); ++i) {
      if (idx[i] != a && static_cast<std::int32_t>(near[a].size()) < kk) near[a].push_back(idx[i]);
    }
  }
  });
  return near;
}

// Double bridge on positions p1 < p2 < p3: A B C D -> A C B D.
std::vector<std::int32_t> double_bridge(const std::vector<std::int32_t>& t, std::mt19937_64& rng) {
  const auto n = t.size();
  // Local variant: the three cuts fall in a window, so the kick stays local
  // and the local search repairs it quickly.
  const std::size_t window = std::min<std::size_t>(n - 1, 50);
  const std::size_t start = rng() % n;
  std::size_t cuts[3];
  for (auto& c : cuts) c = 1 + rng() % window;
  std::sort(cuts, cuts + 3);
  if (cuts[0] == cuts[1] || cuts[1] == cuts[2]) return t;
  std::vector<std::int32_t> r(t.begin() + static_cast<long>(start), t.end());
  r.insert(r.end(), t.begin(), t.begin() + static_cast<long>(start));
  std::vector<std::int32_t> out(r.begin(), r.begin() + static_cast<long>(cuts[0]));
  out.insert(out.end(), r.begin() + static_cast<long>(cuts[1]), r.begin() + static_cast<long>(cuts[2]));
  out.insert(out.end(), r.begin() + static_cast<long>(cuts[0]), r.begin() + static_cast<long>(cuts[1]));
  out.insert(out.end(), r.begin() + static_cast<long>(cuts[2]), r.end());
  return out;
}

// Exact closed tour by Held–Karp dynamic programming, for n <= 12.
std::vector<std::int32_t> exact_tour(const CostMatrix& d) {
  const auto n = static_cast<std::int32_t>(d.rows());
  const double inf = std::numeric_limits<double>::infinity();
  const std::uint32_t full = (1u << n) - 1;
  std::vector<double> dp(static_cast<std::size_t>(full + 1) * n, inf);
  std::vector<std::int8_t> from(dp.size(), -1);
  dp[1u * n + 0] = 0.0;
  for (std::uint32_t s = 1; s <= full; s += 2) {  // sets containing node 0
    for (std::int32_t v = 0; v < n; ++v) {
      const double cur = dp[s * n + v];
      if (cur == inf) continue;
      for (std::int32_t w = 1; w < n; ++w) {
        if (s & (1u << w)) continue;
        const std::size_t k = (s | (1u << w)) * n + w;
        if (cur + d(v, w) < dp[k]) {
          dp[k] = cur + d(v, w);
          from[k] = static_cast<std::int8_t>(v);
        }
      }
    }
  }
  std::int32_t last = 0;
  double best = inf;
  for (std::int32_t v = 1; v < n; ++v) {
    if (dp[full * n + v] + d(v, 0) < best) {
      best = dp[full * n + v] + d(v, 0);
      last = v;
    }
  }
  std::vector<std::int32_t> order;
  std::uint32_t s = full;
  for (std::int32_t v = last; v != 0;) {
    order.push_back(v);
    const std::int32_t p = from[s * n + v];
    s &= ~(1u << v);
    v = p;
  }
  order.push_back(0);
  std::reverse(order.begin(), order.end());
  return order;
}

}  // namespace

double tour_length(const CostMatrix& cost, const std::vector<std::int32_t>& order, bool closed) {
  double length = 0.0;
  for (std::size_t i = 1; i < order.size(); ++i) length += cost(order[i - 1], order[i]);
  if (closed && order.size() > 1) length += cost(order.back(), order.front());
  return length;
}

double held_karp_bound(const CostMatrix& cost, double upper, int iterations, double time_budget_s, bool* budget_hit) {
  if (budget_hit != nullptr) *budget_hit = false;
  const auto start = Clock::now();
  const auto n = static_cast<std::int32_t>(cost.rows());
  if (n <= 1) return 0.0;
  if (n == 2) return 2.0 * cost(0, 1);
  std::vector<double> pi(n, 0.0), key(n);
  std::vector<std::int32_t> parent(n), degree(n), out;  // out: the nodes not in the tree yet
  double best = -std::numeric_limits<double>::infinity();
  double lambda = 2.0;
  int since_improvement = 0;
  for (int it = 0; it < iterations; ++it) {
    if (it > 0 && std::chrono::duration<double>(Clock::now() - start).count() > time_budget_s) {
      if (budget_hit != nullptr) *budget_hit = true;
      break;
    }
    // Minimum spanning tree on nodes 1..n-1 (Prim, dense), costs c + π_i + π_j:
    // one pass per step over the nodes still out, which updates their keys
    // and picks the next (the cheapest, ties to the lowest index).
    std::fill(degree.begin(), degree.end(), 0);
    out.resize(static_cast<std::size_t>(n - 1));
    std::iota(out.begin(), out.end(), 1);
    std::fill(key.begin(), key.end(), std::numeric_limits<double>::infinity());
    parent[1] = -1;
    double tree = 0.0;
    std::int32_t u = 1;
    key[1] = 0.0;
    std::size_t at = 0;  // u's place in `out`
    while (!out.empty()) {
      tree += key[u];
      if (parent[u] >= 0) {
        ++degree[u];
        ++degree[parent[u]];
      }
      out[at] = out.back();
      out.pop_back();
      std::int32_t next = -1;
      for (std::size_t k = 0; k < out.size(); ++k) {
        const std::int32_t v = out[k];
        const double w = cost(v, u) + pi[u] + pi[v];  // column u: contiguous
        if (w < key[v]) {
          key[v] = w;
          parent[v] = u;
        }
        if (next < 0 || key[v] < key[next] || (key[v] == key[next] && v < next)) {
          next = v;
          at = k;
        }
      }
      u = next;
    }
    // Node 0 joins with its two cheapest edges.
    double e1 = std::numeric_limits<double>::infinity(), e2 = e1;
    std::int32_t v1 = -1, v2 = -1;
    for (std::int32_t v = 1; v < n; ++v) {
      const double w = cost(v, 0) + pi[0] + pi[v];
      if (w < e1) {
        e2 = e1;
        v2 = v1;
        e1 = w;
        v1 = v;
      } else if (w < e2) {
        e2 = w;
        v2 = v;
      }
    }
    degree[0] = 2;
    ++degree[v1];
    ++degree[v2];
    const double value = tree + e1 + e2 - 2.0 * std::accumulate(pi.begin(), pi.end(), 0.0);
    if (it == 0 || value > best + 1e-12 * std::abs(best)) {
      best = value;
      since_improvement = 0;
    } else if (++since_improvement >= 10) {
      lambda /= 2.0;
      since_improvement = 0;
    }
    double norm2 = 0.0;
    for (std::int32_t v = 0; v < n; ++v) norm2 += (degree[v] - 2.0) * (degree[v] - 2.0);
    if (norm2 == 0.0) return value;  // the 1-tree is a tour: optimal
    if (lambda < 1e-6) break;
    const double step = lambda * std::max(upper - value, 1e-12 * upper) / norm2;
    for (std::int32_t v = 0; v < n; ++v) pi[v] += step * (degree[v] - 2.0);
  }
  return best;
}

double gap_to_bound_pct(double length, double bound) {
  const double gap = bound > 0.0 ? 100.0 * (length / bound - 1.0) : 0.0;
  return gap < 0.0 && gap > -1e-9 ? 0.0 : gap;
}

TspResult solve_tsp(const CostMatrix& input, const TspOptions& options) {
  const auto start_time = Clock::now();
  TspResult result;
  const auto n0 = static_cast<std::int32_t>(input.rows());
  if (n0 == 0) return result;
  if (n0 <= 3 && options.closed) {
    result.order.resize(n0);
    std::iota(result.order.begin(), result.order.end(), 0);
    result.length = tour_length(input, result.order, true);
    result.lower_bound = result.length;
    return result;
  }
  // An open path is a closed tour through a dummy node that costs nothing to
  // reach (only from `start` when one is given).
  CostMatrix d = input;
  std::int32_t dummy = -1;
  double big = 0.0;
  if (!options.closed) {
    dummy = n0;
    d.conservativeResize(n0 + 1, n0 + 1);
    big = 10.0 * (input.maxCoeff() + 1.0) * n0;
    for (std::int32_t v = 0; v < n0; ++v) {
      const double w = options.start < 0 || v == options.start ? 0.0 : big;
      d(dummy, v) = d(v, dummy) = w;
    }
    d(dummy, dummy) = 0.0;
  }
  const auto n = static_cast<std::int32_t>(d.rows());
  const auto near = neighbour_lists(d, options.neighbours);
  Tour tour(d, n <= 12 ? exact_tour(d) : greedy_tour(d, near));
  std::vector<char> dont_look(n, 0);
  std::vector<std::int32_t> queue(n);
  std::iota(queue.rbegin(), queue.rend(), 0);
  local_search(tour, near, dont_look, queue);
  std::vector<std::int32_t> best = tour.order();
  double best_length = tour_length(d, best, true);

  // Iterated local search: kick, repair, keep if not worse.
  std::mt19937_64 rng(options.seed);
  const std::int64_t max_kicks = options.max_kicks >= 0 ? options.max_kicks : 20LL * n;
  for (std::int64_t k = 0; k < max_kicks && n > 12; ++k) {
    if ((k & 15) == 0 && std::chrono::duration<double>(Clock::now() - start_time).count() > options.time_budget_s) {
      result.budget_hit = true;
      break;
    }
    const std::vector<std::int32_t> kicked = double_bridge(best, rng);
    Tour trial(d, kicked);
    // Only the nodes around the kick need looking at.
    std::fill(dont_look.begin(), dont_look.end(), 1);
    queue.clear();
    for (std::int32_t i = 0; i < n; ++i) {
      if (kicked[i] != best[i] || kicked[(i + 1) % n] != best[(i + 1) % n]) {
        if (dont_look[kicked[i]]) {
          dont_look[kicked[i]] = 0;
          queue.push_back(kicked[i]);
        }
      }
    }
    local_search(trial, near, dont_look, queue);
    const double length = tour_length(d, trial.order(), true);
    if (length < best_length - kEps) {
      best = trial.order();
      best_length = length;
    }
    ++result.kicks;
  }

  // Back to the caller's nodes: rotate so the dummy (open) or node 0 (closed) leads.
  const auto lead = std::find(best.begin(), best.end(), options.closed ? 0 : dummy);
  std::rotate(best.begin(), lead, best.end());
  if (!options.closed) {
    best.erase(best.begin());
    if (options.start >= 0 && best.front() != options.start) std::reverse(best.begin(), best.end());
  }
  result.order = std::move(best);
  result.length = tour_length(input, result.order, options.closed);
  bool bound_cut = false;
  result.lower_bound = held_karp_bound(d, best_length, 300, std::max(1.0, 2.0 * options.time_budget_s), &bound_cut);
  result.budget_hit = result.budget_hit || bound_cut;
  // Open paths: the bound is on the augmented instance. Without a start its
  // optimum is the path's optimum; with one, every tour pays `big` exactly
  // once (the dummy's edge to the path's other end), so subtract it.
  if (!options.closed && options.start >= 0) result.lower_bound -= big;
  result.gap_pct = gap_to_bound_pct(result.length, result.lower_bound);
  result.seconds = std::chrono::duration<double>(Clock::now() - start_time).count();
  return result;
}

}  // namespace coverpath
