#include "joint_tour.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/robot/kinematics.h"
#include "coverpath/tour/tsp.h"
#include "layered_graph.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace coverpath::detail {

std::uint64_t LegPrices::key(std::int32_t cluster_a, std::int32_t node_a, std::int32_t cluster_b, std::int32_t node_b) {
  // (cluster + 1) · 4096 + node in 32 bits: home is 0; a viewpoint has at
  // most 360 rotations × 8 branches = 2,880 configurations.
  const auto end = [](std::int32_t c, std::int32_t n) {
    if (n < 0 || n >= (1 << kNodeBits) || c + 1 < 0 || c + 1 >= (1 << (32 - kNodeBits))) {
      throw Error(ErrorKind::kInternal, "leg price key out of range (cluster " + std::to_string(c) + ", configuration " +
                                            std::to_string(n) + ")");
    }
    return (static_cast<std::uint64_t>(c + 1) << kNodeBits) | static_cast<std::uint64_t>(n);
  };
  const std::uint64_t a = end(cluster_a, node_a), b = end(cluster_b, node_b);
  return (std::min(a, b) << 32) | std::max(a, b);
}

void LegPrices::record(std::uint64_t key, double value) {
  seconds[key] = value;
  if (value == kFree) return;
  for (const std::uint64_t end : {key >> 32, key & 0xffffffffu}) {
    const auto i = static_cast<std::size_t>(end >> kNodeBits);  // cluster + 1
    if (i >= dear_.size()) dear_.resize(i + 1, 0);
    dear_[i] = 1;
  }
}

namespace {

constexpr double kEps = 1e-9;  // an improvement smaller than this is rounding

// The tour as the local search sees it: stop 0 is home, then the viewpoints
// (local indices 0..n-1 into `kept`), back to home.
class TourSearch {
 public:
  TourSearch(const Cell& cell, const Sequence& seed, const std::vector<std::vector<Node>>& nodes, const LegPrices& prices)
      : metric_(cell), robot_(cell.robot), home_(cell.home), nodes_(nodes), prices_(prices), n_(seed.order.size()) {
    clusters_ = seed.order;
    tour_.resize(n_ + 1);
    tour_[0] = home();
    sel_.assign(n_ + 1, 0);
    for (std::size_t k = 0; k < n_; ++k) {
      tour_[k + 1] = static_cast<std::int32_t>(k);
      sel_[k] = seed.node[k];
    }
    positions();
  }

  std::int32_t home() const { return static_cast<std::int32_t>(n_); }

  // Leg time between stops v and w in configurations a and b, as far as it is known.
  double cost(std::int32_t v, std::int32_t a, std::int32_t w, std::int32_t b) const {
    if (!prices_.plain(cluster(v), cluster(w))) {
      const auto it = prices_.seconds.find(key(v, a, w, b));
      if (it != prices_.seconds.end() && it->second >= 0.0) return it->second;
      if (it != prices_.seconds.end() && it->second == LegPrices::kBlocked) {
        return metric_(q(v, a), q(w, b)) + LegPrices::kBlockedExtraS;
      }
    }
    return metric_(q(v, a), q(w, b));
  }
  double cost(std::int32_t v, std::int32_t w) const { return cost(v, sel_[v], w, sel_[w]); }
  double total() const {
    double sum = 0.0;
    for (std::size_t k = 0; k <= n_; ++k) sum += cost(tour_[k], tour_[(k + 1) % (n_ + 1)]);
    return sum;
  }

  // The layered graph over the current order: every configuration again, exactly.
  void choose_configurations() {
    if (n_ == 0) return;
    LayeredGraph graph;
    graph.sizes.resize(n_);
    graph.home.resize(n_);
    graph.step.resize(n_);
    tbb::parallel_for(std::size_t{0}, n_, [&](std::size_t k) {
      const std::int32_t v = tour_[k + 1], w = k + 1 < n_ ? tour_[k + 2] : home();
      const std::int32_t here = size(v), next = size(w);
      graph.sizes[k] = here;
      for (std::int32_t a = 0; a < here; ++a) graph.home[k].push_back(cost(home(), 0, v, a));
      if (k + 1 == n_) return;
      graph.step[k].reserve(static_cast<std::size_t>(here) * static_cast<std::size_t>(next));
      for (std::int32_t a = 0; a < here; ++a)
        for (std::int32_t b = 0; b < next; ++b) graph.step[k].push_back(cost(v, a, w, b));
    });
    const Route route = best_path(graph);
    for (std::size_t k = 0; k < n_; ++k) sel_[tour_[k + 1]] = route.node[k];
  }

  // Reverses a stretch of the order where that shortens it; true if any did.
  bool two_opt() {
    bool any = false;
    const std::size_t stops = n_ + 1;
    struct Move {
      double gain;
      std::int32_t w;
    };
    std::vector<Move> moves;
    for (std::size_t i = 0; i < stops; ++i) {
      const std::int32_t a = tour_[i], b = tour_[(i + 1) % stops];
      // New legs a–w and b–x, the stretch between them turned round: the
      // best few by what is known, then (with `free`) their legs checked.
      moves.clear();
      for (const std::int32_t w : near_[a]) {
        const std::int32_t x = tour_[(pos_[w] + 1) % stops];
        if (w == b || x == a) continue;
        const double gain = cost(a, b) + cost(w, x) - cost(a, w) - cost(b, x);
        if (gain > kEps) moves.push_back({gain, w});
      }
      if (moves.empty()) continue;
      best_first(moves);
      if (learn_) {
        std::vector<Leg> legs;
        for (const Move& m : moves) {
          const std::int32_t x = tour_[(pos_[m.w] + 1) % stops];
          legs.push_back({a, sel_[a], m.w, sel_[m.w]});
          legs.push_back({b, sel_[b], x, sel_[x]});
        }
        check(legs);
        for (Move& m : moves) {
          const std::int32_t x = tour_[(pos_[m.w] + 1) % stops];
          m.gain = cost(a, b) + cost(m.w, x) - cost(a, m.w) - cost(b, x);
        }
        best_first(moves);
        if (moves.front().gain <= kEps) continue;
      }
      const std::size_t j = pos_[moves.front().w];
      if (j > i) {
        std::reverse(tour_.begin() + static_cast<std::ptrdiff_t>(i) + 1, tour_.begin() + static_cast<std::ptrdiff_t>(j) + 1);
      } else {
        std::reverse(tour_.begin() + static_cast<std::ptrdiff_t>(j) + 1, tour_.begin() + static_cast<std::ptrdiff_t>(i) + 1);
      }
      positions();
      ++moves_;
      any = true;
    }
    return any;
  }

  // Moves a run of one to three viewpoints elsewhere (either way round)
  // where that shortens the tour; a single viewpoint takes its best
  // configuration at the new place. True if any moved.
  bool or_opt() {
    bool any = false;
    const std::size_t stops = n_ + 1;
    struct Move {
      double gain;
      std::int32_t u, v, node;  // between u and v; node: a single viewpoint's configuration there
      bool turned;
    };
    std::vector<Move> moves;
    for (std::size_t length = 1; length <= 3 && length < n_; ++length) {
      for (std::size_t i = 1; i + length <= n_ + 1; ++i) {
        const std::int32_t p = tour_[i - 1], first = tour_[i], last = tour_[i + length - 1];
        const std::int32_t x = tour_[(i + length) % stops];
        if (cost(p, first) + cost(last, x) - cost(p, x) <= kEps) continue;
        auto inside = [&](std::int32_t s) { return pos_[s] >= i && pos_[s] < i + length; };
        auto gain = [&](const Move& m) {
          const std::int32_t in = m.turned ? last : first, out = m.turned ? first : last;
          const std::int32_t in_node = m.node >= 0 ? m.node : sel_[in], out_node = m.node >= 0 ? m.node : sel_[out];
          return cost(p, first) + cost(last, x) - cost(p, x) -
                 (cost(m.u, sel_[m.u], in, in_node) + cost(out, out_node, m.v, sel_[m.v]) - cost(m.u, m.v));
        };
        moves.clear();
        auto weigh = [&](std::int32_t u, std::int32_t v) {  // between consecutive stops u, v
          if (inside(u) || inside(v) || (u == p && v == x)) return;
          if (length == 1) {
            for (std::int32_t c = 0; c < size(first); ++c) moves.push_back({0.0, u, v, c, false});
          } else {
            for (const bool turned : {false, true}) moves.push_back({0.0, u, v, -1, turned});
          }
        };
        for (const std::int32_t end : {first, last}) {
          for (const std::int32_t w : near_[end]) {
            const std::size_t j = pos_[w];
            weigh(w, tour_[(j + 1) % stops]);
            weigh(tour_[(j + stops - 1) % stops], w);
          }
        }
        for (Move& m : moves) m.gain = gain(m);
        std::erase_if(moves, [](const Move& m) { return m.gain <= kEps; });
        if (moves.empty()) continue;
        best_first(moves);
        if (learn_) {
          std::vector<Leg> legs{{p, sel_[p], x, sel_[x]}};
          for (const Move& m : moves) {
            const std::int32_t in = m.turned ? last : first, out = m.turned ? first : last;
            legs.push_back({m.u, sel_[m.u], in, m.node >= 0 ? m.node : sel_[in]});
            legs.push_back({out, m.node >= 0 ? m.node : sel_[out], m.v, sel_[m.v]});
          }
          check(legs);
          for (Move& m : moves) m.gain = gain(m);
          best_first(moves);
          if (moves.front().gain <= kEps) continue;
        }
        const Move& best = moves.front();
        // Take the run out, then put it in after best.u (best.v follows it,
        // or home closes the tour after it).
        std::vector<std::int32_t> run(tour_.begin() + static_cast<std::ptrdiff_t>(i),
                                      tour_.begin() + static_cast<std::ptrdiff_t>(i + length));
        if (best.turned) std::reverse(run.begin(), run.end());
        tour_.erase(tour_.begin() + static_cast<std::ptrdiff_t>(i), tour_.begin() + static_cast<std::ptrdiff_t>(i + length));
        const auto at = std::find(tour_.begin(), tour_.end(), best.u) - tour_.begin();
        tour_.insert(tour_.begin() + at + 1, run.begin(), run.end());
        if (best.node >= 0) sel_[first] = best.node;
        positions();
        ++moves_;
        any = true;
      }
    }
    return any;
  }

  Sequence result(const Cell& cell, double cost) const {
    std::vector<std::int32_t> order, node;
    for (std::size_t k = 1; k <= n_; ++k) {
      order.push_back(clusters_[static_cast<std::size_t>(tour_[k])]);
      node.push_back(sel_[tour_[k]]);
    }
    return unwrapped_sequence(cell, order, node, nodes_, cost);
  }

  std::int32_t moves() const { return moves_; }
  void find_neighbours() { neighbours(); }
  // From now on, check every leg a move would add with `prices.free` (the
  // same prices this search reads) before taking the move.
  void check_legs(LegPrices& prices) { learn_ = &prices; }

 private:
  // A leg between stops v and w in configurations a and b.
  struct Leg {
    std::int32_t v, a, w, b;
  };
  static constexpr std::size_t kChecked = 2;  // moves per place whose legs are checked

  // The moves sorted best first (ties in the order found), cut to the few checked.
  template <typename Move>
  static void best_first(std::vector<Move>& moves) {
    std::stable_sort(moves.begin(), moves.end(), [](const Move& x, const Move& y) { return x.gain > y.gain; });
    if (moves.size() > kChecked) moves.resize(kChecked);
  }

  // `free` on every leg not checked yet, in parallel (each leg once).
  void check(const std::vector<Leg>& legs) {
    std::vector<std::uint64_t> keys;
    std::vector<Leg> todo;
    for (const Leg& l : legs) {
      const std::uint64_t k = key(l.v, l.a, l.w, l.b);
      if (prices_.seconds.count(k) || std::find(keys.begin(), keys.end(), k) != keys.end()) continue;
      keys.push_back(k);
      todo.push_back(l);
    }
    std::vector<char> free(todo.size());
    tbb::parallel_for(std::size_t{0}, todo.size(), [&](std::size_t t) {
      free[t] = learn_->free(q(todo[t].v, todo[t].a), q(todo[t].w, todo[t].b));
    });
    for (std::size_t t = 0; t < todo.size(); ++t) learn_->record(keys[t], free[t] ? LegPrices::kFree : LegPrices::kBlocked);
  }

  std::uint64_t key(std::int32_t v, std::int32_t a, std::int32_t w, std::int32_t b) const {
    return LegPrices::key(cluster(v), v == home() ? 0 : a, cluster(w), w == home() ? 0 : b);
  }
  std::int32_t cluster(std::int32_t v) const { return v == home() ? -1 : clusters_[static_cast<std::size_t>(v)]; }
  std::int32_t size(std::int32_t v) const {
    return v == home() ? 1 : static_cast<std::int32_t>(nodes_[static_cast<std::size_t>(cluster(v))].size());
  }
  const Joints& q(std::int32_t v, std::int32_t a) const {
    return v == home() ? home_ : nodes_[static_cast<std::size_t>(cluster(v))][static_cast<std::size_t>(a)].q;
  }

  void positions() {
    pos_.resize(n_ + 1);
    for (std::size_t k = 0; k <= n_; ++k) pos_[tour_[k]] = k;
  }

  // Per viewpoint, the few others the arm reaches quickest (in their best
  // configurations), among the nearest by nozzle tip; home has none.
  void neighbours() {
    constexpr std::size_t kByTip = 24, kKept = 10;
    near_.assign(n_ + 1, {});
    if (n_ < 2) return;
    std::vector<Eigen::Vector3d> tip(n_);
    for (std::size_t v = 0; v < n_; ++v) tip[v] = forward_kinematics(robot_, q(static_cast<std::int32_t>(v), 0)).translation();
    tbb::parallel_for(std::size_t{0}, n_, [&](std::size_t v) {
      std::vector<std::pair<double, std::int32_t>> by_tip;
      by_tip.reserve(n_ - 1);
      for (std::size_t w = 0; w < n_; ++w)
        if (w != v) by_tip.emplace_back((tip[w] - tip[v]).squaredNorm(), static_cast<std::int32_t>(w));
      const std::size_t k = std::min(kByTip, by_tip.size());
      std::partial_sort(by_tip.begin(), by_tip.begin() + static_cast<std::ptrdiff_t>(k), by_tip.end());
      std::vector<std::pair<double, std::int32_t>> by_time;
      for (std::size_t r = 0; r < k; ++r) {
        const std::int32_t w = by_tip[r].second;
        double t = std::numeric_limits<double>::infinity();
        for (std::int32_t a = 0; a < size(static_cast<std::int32_t>(v)); ++a)
          for (std::int32_t b = 0; b < size(w); ++b) t = std::min(t, metric_(q(static_cast<std::int32_t>(v), a), q(w, b)));
        by_time.emplace_back(t, w);
      }
      std::sort(by_time.begin(), by_time.end());
      for (std::size_t r = 0; r < std::min(kKept, by_time.size()); ++r) near_[v].push_back(by_time[r].second);
    });
  }

  Metric metric_;
  const ArmModel& robot_;
  Joints home_;
  const std::vector<std::vector<Node>>& nodes_;
  const LegPrices& prices_;
  LegPrices* learn_ = nullptr;  // with check_legs: where the legs a move would add are checked and recorded
  std::size_t n_;
  std::vector<std::int32_t> clusters_;           // local index → cluster id
  std::vector<std::int32_t> tour_;               // stops in order, home first
  std::vector<std::size_t> pos_;                 // stop → its place in tour_
  std::vector<std::int32_t> sel_;                // stop → its configuration
  std::vector<std::vector<std::int32_t>> near_;  // stop → its neighbours
  std::int32_t moves_ = 0;
};

}  // namespace

JointTour order_by_joint_time(const Cell& cell, const Sequence& seed, const std::vector<std::vector<Node>>& nodes,
                              LegPrices& prices, const std::function<std::int32_t(const Sequence&)>& price) {
  // The first pass runs on what is known (fast, from a seed it may change
  // everywhere); `free` checks legs only in the passes after it.
  TourSearch search(cell, seed, nodes, prices);
  search.find_neighbours();
  JointTour out;
  constexpr int kMaxRounds = 200, kPasses = 6;
  Sequence best;
  for (int pass = 0; pass < kPasses; ++pass) {
    double cost = search.total();
    for (int round = 0; round < kMaxRounds; ++round) {
      ++out.rounds;
      const bool moved = search.two_opt() | search.or_opt();
      search.choose_configurations();
      const double now = search.total();
      const bool better = now < cost - kEps;
      cost = now;
      if (!moved || !better) break;
    }
    best = search.result(cell, cost);
    ++out.passes;
    if (!price || price(best) == 0) break;
    if (prices.free) search.check_legs(prices);
  }
  out.moves = search.moves();
  out.sequence = std::move(best);
  // Everything priced as it now stands: the seed again, and the better of the two.
  out.sequence.cost = priced_cost(cell, out.sequence, nodes, prices);
  out.seed_cost = priced_cost(cell, seed, nodes, prices);
  if (out.seed_cost < out.sequence.cost) {
    out.sequence = seed;
    out.sequence.cost = out.seed_cost;
  }
  return out;
}

double priced_cost(const Cell& cell, const Sequence& sequence, const std::vector<std::vector<Node>>& nodes,
                   const LegPrices& prices) {
  return TourSearch(cell, sequence, nodes, prices).total();
}

namespace {

// Half the sum over the stops of the best configuration's two quickest legs.
double two_legs_bound(const Cell& cell, const std::vector<std::int32_t>& kept, const std::vector<std::vector<Node>>& nodes) {
  const Metric metric(cell);
  // Every configuration of every stop (home is stop n), with its stop.
  struct Config {
    const Joints* q;
    std::int32_t stop;
  };
  std::vector<Config> all;
  const auto n = static_cast<std::int32_t>(kept.size());
  for (std::int32_t s = 0; s < n; ++s)
    for (const Node& node : nodes[static_cast<std::size_t>(kept[static_cast<std::size_t>(s)])]) all.push_back({&node.q, s});
  all.push_back({&cell.home, n});
  if (n == 0) return 0.0;
  // Sorted by the first joint's angle (mod 2π): a configuration farther than
  // its second-quickest leg so far in that joint alone cannot beat it.
  auto angle = [](const Joints& q) { return q[0] - 2.0 * M_PI * std::floor(q[0] / (2.0 * M_PI)); };
  std::sort(all.begin(), all.end(), [&](const Config& a, const Config& b) {
    const double x = angle(*a.q), y = angle(*b.q);
    return x != y ? x < y : a.stop < b.stop;
  });
  const std::size_t count = all.size();
  std::vector<double> two(count);  // per configuration: its two quickest legs to other stops
  tbb::parallel_for(std::size_t{0}, count, [&](std::size_t i) {
    double first = std::numeric_limits<double>::infinity(), second = first;
    const double here = angle(*all[i].q);
    // Forward, then backward up to where forward stopped: each configuration once.
    std::size_t forward = count;
    for (const int dir : {1, -1}) {
      for (std::size_t step = 1; step < (dir > 0 ? count : count - forward + 1); ++step) {
        const std::size_t k = (i + (dir > 0 ? step : count - step)) % count;
        double gap = std::abs(angle(*all[k].q) - here);
        gap = std::min(gap, 2.0 * M_PI - gap);
        // The first joint alone takes this long over the gap: sorted by
        // angle, going on this way only widens it (until half a turn, past
        // which the other direction comes nearer).
        if (metric.joint_time(0, gap) >= second) {
          if (dir > 0) forward = step;
          break;
        }
        if (all[k].stop == all[i].stop) continue;
        const double t = metric(*all[i].q, *all[k].q);
        if (t < first) {
          second = first;
          first = t;
        } else if (t < second) {
          second = t;
        }
      }
    }
    two[i] = first + second;
  });
  std::vector<double> best(static_cast<std::size_t>(n) + 1, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < count; ++i) {
    auto& b = best[static_cast<std::size_t>(all[i].stop)];
    b = std::min(b, two[i]);
  }
  double sum = 0.0;
  for (const double b : best) sum += std::isfinite(b) ? b : 0.0;
  return 0.5 * sum;
}

}  // namespace

double joint_tour_lower_bound(const Cell& cell, const std::vector<std::int32_t>& kept,
                              const std::vector<std::vector<Node>>& nodes, double upper) {
  const double two_legs = two_legs_bound(cell, kept, nodes);
  const std::size_t n = kept.size();
  if (n < 3 || n > kHeldKarpStops || !(upper > 0.0)) return two_legs;
  // Between two stops, the quickest of their configurations' legs: any
  // program is a closed tour over the stops that costs at least these, so
  // the Held–Karp bound of that TSP bounds it too.
  const Metric metric(cell);
  CostMatrix cost = CostMatrix::Zero(static_cast<Eigen::Index>(n + 1), static_cast<Eigen::Index>(n + 1));
  auto configs = [&](std::size_t v) -> std::vector<const Joints*> {
    std::vector<const Joints*> out;
    if (v == n) return {&cell.home};
    for (const Node& node : nodes[static_cast<std::size_t>(kept[v])]) out.push_back(&node.q);
    return out;
  };
  tbb::parallel_for(std::size_t{0}, n + 1, [&](std::size_t v) {
    const auto here = configs(v);
    for (std::size_t w = v + 1; w <= n; ++w) {
      double best = std::numeric_limits<double>::infinity();
      for (const Joints* a : here)
        for (const Joints* b : configs(w)) best = std::min(best, metric(*a, *b));
      cost(static_cast<Eigen::Index>(v), static_cast<Eigen::Index>(w)) = best;
    }
  });
  for (std::size_t v = 0; v <= n; ++v)
    for (std::size_t w = 0; w < v; ++w)
      cost(static_cast<Eigen::Index>(v), static_cast<Eigen::Index>(w)) = cost(static_cast<Eigen::Index>(w), static_cast<Eigen::Index>(v));
  // A count of steps ends it (the time budget is a net far above it), so the bound is the same on every run.
  return std::max(two_legs, held_karp_bound(cost, upper, kHeldKarpSteps, 60.0));
}

}  // namespace coverpath::detail
