#include "coverpath/tour/coverage_tour.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/segment/ccvt.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <limits>
#include <queue>

namespace coverpath {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
constexpr double kInf = std::numeric_limits<double>::infinity();

// The generator graph in compressed rows, weights inline (Dijkstra's hot loop).
struct Graph {
  struct Arc {
    std::int32_t to, pair;
    double length;
  };
  std::vector<std::int32_t> offsets;
  std::vector<Arc> arcs;
};

Graph build_graph(const ClusterGeodesics& g, std::int32_t m) {
  Graph graph;
  graph.offsets.assign(static_cast<std::size_t>(m) + 1, 0);
  for (const AdjacentPair& p : g.pairs) {
    ++graph.offsets[p.a + 1];
    ++graph.offsets[p.b + 1];
  }
  for (std::int32_t v = 0; v < m; ++v) graph.offsets[v + 1] += graph.offsets[v];
  graph.arcs.resize(2 * g.pairs.size());
  std::vector<std::int32_t> fill(graph.offsets.begin(), graph.offsets.end() - 1);
  for (std::size_t p = 0; p < g.pairs.size(); ++p) {
    const AdjacentPair& pair = g.pairs[p];
    graph.arcs[fill[pair.a]++] = {pair.b, static_cast<std::int32_t>(p), pair.length_m};
    graph.arcs[fill[pair.b]++] = {pair.a, static_cast<std::int32_t>(p), pair.length_m};
  }
  return graph;
}

// Single-source Dijkstra over the generator graph; `pred` holds the pair used
// to reach each node. Stops early once `stop` is settled (when >= 0).
void dijkstra(const Graph& graph, std::int32_t source, std::vector<double>& dist, std::vector<std::int32_t>& pred,
              std::int32_t stop = -1) {
  std::fill(dist.begin(), dist.end(), kInf);
  std::fill(pred.begin(), pred.end(), -1);
  using Item = std::pair<double, std::int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  dist[source] = 0.0;
  heap.emplace(0.0, source);
  while (!heap.empty()) {
    const auto [d, u] = heap.top();
    heap.pop();
    if (d > dist[u]) continue;
    if (u == stop) return;
    for (std::int32_t a = graph.offsets[u]; a < graph.offsets[u + 1]; ++a) {
      const Graph::Arc& arc = graph.arcs[a];
      const double nd = d + arc.length;
      if (nd < dist[arc.to]) {
        dist[arc.to] = nd;
        pred[arc.to] = arc.pair;
        heap.emplace(nd, arc.to);
      }
    }
  }
}

// Appends the geodesic from cluster u to cluster v (adjacent pairs chained
// along the Dijkstra path) to the polyline; the first point is skipped when
// the polyline already ends there.
void append_path(const Graph& graph, const ClusterGeodesics& g, std::int32_t u, std::int32_t v,
                 std::vector<double>& dist, std::vector<std::int32_t>& pred, CoverageTour& tour) {
  dijkstra(graph, u, dist, pred, v);
  if (dist[v] == kInf) return;
  std::vector<std::int32_t> chain;  // pair indices from v back to u
  for (std::int32_t x = v; x != u;) {
    const AdjacentPair& pair = g.pairs[pred[x]];
    chain.push_back(pred[x]);
    x = pair.a == x ? pair.b : pair.a;
  }
  std::int32_t at = u;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    const AdjacentPair& pair = g.pairs[*it];
    const bool forward = pair.a == at;
    const auto& pts = pair.path.points;
    const auto& faces = pair.path.faces;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const std::size_t i = forward ? k : pts.size() - 1 - k;
      if (k == 0 && !tour.polyline.empty() && static_cast<std::int32_t>(tour.polyline.size()) >
                                                   tour.polyline_part_starts.back()) {
        continue;  // the junction point is already there
      }
      tour.polyline.push_back(pts[i]);
      tour.polyline_faces.push_back(faces[i]);
    }
    at = forward ? pair.b : pair.a;
  }
}

}  // namespace

CostMatrix generator_cost_matrix(const ClusterGeodesics& g, const std::vector<std::int32_t>& clusters,
                                 std::int32_t num_clusters) {
  const Graph graph = build_graph(g, num_clusters);
  const auto k = static_cast<Eigen::Index>(clusters.size());
  CostMatrix cost(k, k);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, k, 4), [&](const auto& range) {
    std::vector<double> dist(static_cast<std::size_t>(num_clusters));
    std::vector<std::int32_t> pred(static_cast<std::size_t>(num_clusters));
    for (Eigen::Index i = range.begin(); i != range.end(); ++i) {
      dijkstra(graph, clusters[i], dist, pred);
      // Column i (contiguous in Eigen's column-major storage, and owned by
      // this thread alone): no strided writes, no false sharing.
      for (Eigen::Index j = 0; j < k; ++j) cost(j, i) = dist[clusters[j]];
    }
  });
  // Exact symmetry: Dijkstra from both ends can differ in the last bit.
  // Done in tiles to keep both the row and the column walk in cache.
  constexpr Eigen::Index kTile = 64;
  for (Eigen::Index bi = 0; bi < k; bi += kTile)
    for (Eigen::Index bj = bi; bj < k; bj += kTile)
      for (Eigen::Index j = bj; j < std::min(k, bj + kTile); ++j)
        for (Eigen::Index i = bi; i < std::min(k, bi + kTile) && i < j; ++i) {
          const double v = std::min(cost(i, j), cost(j, i));
          cost(i, j) = cost(j, i) = v;
        }
  return cost;
}

CoverageTour coverage_tour(const TriMesh& mesh, const Segmentation& seg, const ClusterGeodesics& g,
                           const TourOptions& options) {
  (void)mesh;
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  std::int32_t start_cluster = options.start.cluster;
  if (start_cluster >= m || start_cluster < -1) {
    throw OptionError("--start " + std::to_string(start_cluster) + " is not a cluster id (0 .. " +
                      std::to_string(m - 1) + ")");
  }
  if (start_cluster < 0 && options.start.point) {
    double best = std::numeric_limits<double>::infinity();
    for (const Cluster& c : seg.clusters) {
      const double d = (c.generator - *options.start.point).norm();
      if (d < best) {
        best = d;
        start_cluster = c.id;
      }
    }
  }
  CoverageTour tour;
  tour.closed = options.closed;
  tour.start_cluster = options.closed ? -1 : start_cluster;
  // One tour per edge-connected piece of the mesh. A segmentation's parts
  // may be finer (smooth regions between sharp edges, which clusters do not
  // straddle), but a surface path crosses their borders, so the tour does too.
  std::int32_t num_pieces = 0;
  const std::vector<std::int32_t> face_piece = edge_connected_parts(mesh, &num_pieces);
  std::vector<std::int32_t> piece_of(static_cast<std::size_t>(m));
  std::vector<std::vector<std::int32_t>> members(static_cast<std::size_t>(num_pieces));
  for (const Cluster& c : seg.clusters) {
    piece_of[static_cast<std::size_t>(c.id)] = face_piece[static_cast<std::size_t>(c.generator_face)];
    members[static_cast<std::size_t>(piece_of[static_cast<std::size_t>(c.id)])].push_back(c.id);
  }
  const Graph graph = build_graph(g, m);
  std::vector<double> dist(static_cast<std::size_t>(m));
  std::vector<std::int32_t> pred(static_cast<std::size_t>(m));

  double bounded_m = 0.0;  // the surface legs of the parts that have a bound
  for (std::int32_t p = 0; p < num_pieces; ++p) {
    const auto& ids = members[static_cast<std::size_t>(p)];
    if (ids.empty()) continue;
    auto t = Clock::now();
    CostMatrix cost = generator_cost_matrix(g, ids, m);
    tour.seconds_dijkstra += seconds_since(t);
    // Pairs the graph cannot join (no patch held a path between them): keep
    // them solvable with a prohibitive cost, and say so; a leg the tour
    // takes between them is an explicit hop through the air.
    const Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> joined = cost.array().isFinite();
    std::int64_t unreachable = 0;
    double finite_max = 0.0;
    for (Eigen::Index i = 0; i < cost.size(); ++i)
      if (std::isfinite(cost.data()[i])) finite_max = std::max(finite_max, cost.data()[i]);
    for (Eigen::Index i = 0; i < cost.rows(); ++i)
      for (Eigen::Index j = 0; j < cost.cols(); ++j)
        if (!std::isfinite(cost(i, j))) {
          cost(i, j) = 10.0 * (finite_max + 1.0) * static_cast<double>(ids.size());
          unreachable += i < j;
        }
    tour.unreachable_pairs += unreachable;
    if (unreachable > 0) {
      tour.warnings.push_back("part " + std::to_string(p) + ": " + std::to_string(unreachable) +
                              " generator pairs have no geodesic through the cluster graph; a leg between two of "
                              "them is a hop through the air (tour.in_air_m)");
    }
    t = Clock::now();
    std::int32_t start = -1;
    if (!options.closed && start_cluster >= 0 && piece_of[static_cast<std::size_t>(start_cluster)] == p) {
      start = static_cast<std::int32_t>(std::find(ids.begin(), ids.end(), start_cluster) - ids.begin());
    }
    const TspResult r = solve_tsp(cost, {.closed = options.closed,
                                         .start = start,
                                         .time_budget_s = options.time_budget_s,
                                         .seed = options.seed});
    tour.seconds_tsp += seconds_since(t);
    PartTour part;
    part.part = p;
    for (const std::int32_t local : r.order) part.order.push_back(ids[local]);
    // Its true length: the geodesic legs, and the hops through the air.
    const std::size_t n = r.order.size();
    const std::size_t legs = options.closed && n > 1 ? n : n - 1;
    for (std::size_t k = 0; k < legs; ++k) {
      const std::int32_t a = r.order[k], b = r.order[(k + 1) % n];
      if (joined(a, b)) {
        part.on_surface_m += cost(a, b);
      } else {
        part.in_air_m += (seg.clusters[ids[a]].generator - seg.clusters[ids[b]].generator).norm();
        ++part.hops;
      }
    }
    if (part.hops == 0) part.on_surface_m = r.length;  // the same sum, as the search added it up
    part.length_m = part.on_surface_m + part.in_air_m;
    // A bound over the prohibitive costs bounds nothing: none then.
    part.lower_bound_m = unreachable > 0 ? 0.0 : r.lower_bound;
    part.gap_pct = unreachable > 0 ? 0.0 : r.gap_pct;
    part.kicks = r.kicks;
    part.budget_hit = r.budget_hit;
    if (r.budget_hit) {
      tour.warnings.push_back("part " + std::to_string(p) + ": the tour search ran out of its --tour-time-s (" +
                              std::to_string(options.time_budget_s) + " s) before its fixed amount of work, so this "
                              "tour may differ on a slower or busier machine; raise --tour-time-s for a reproducible "
                              "tour");
    }
    // From the part before (its last generator, or its first when each part's
    // tour closes on itself): no surface joins them, so through the air.
    if (!tour.parts.empty()) {
      const std::vector<std::int32_t>& before = tour.parts.back().order;
      const std::int32_t from = options.closed ? before.front() : before.back();
      tour.in_air_m += (seg.clusters[from].generator - seg.clusters[part.order.front()].generator).norm();
      ++tour.hops;
    }
    tour.on_surface_m += part.on_surface_m;
    tour.in_air_m += part.in_air_m;
    tour.hops += part.hops;
    tour.lower_bound_m += part.lower_bound_m;
    if (unreachable == 0) bounded_m += part.on_surface_m;
    tour.order.insert(tour.order.end(), part.order.begin(), part.order.end());

    // The part's polyline.
    tour.polyline_part_starts.push_back(static_cast<std::int32_t>(tour.polyline.size()));
    const auto& order = part.order;
    if (order.size() == 1) {
      const Cluster& c = seg.clusters[order[0]];
      tour.polyline.push_back(c.generator);
      tour.polyline_faces.push_back(c.generator_face);
    }
    for (std::size_t k = 0; k < legs; ++k) {
      append_path(graph, g, order[k], order[(k + 1) % order.size()], dist, pred, tour);
    }
    tour.parts.push_back(std::move(part));
  }
  for (std::size_t p = 0; p < tour.polyline_part_starts.size(); ++p) {
    const std::size_t begin = static_cast<std::size_t>(tour.polyline_part_starts[p]);
    const std::size_t end = p + 1 < tour.polyline_part_starts.size()
                                ? static_cast<std::size_t>(tour.polyline_part_starts[p + 1])
                                : tour.polyline.size();
    for (std::size_t i = begin + 1; i < end; ++i) tour.polyline_length_m += (tour.polyline[i] - tour.polyline[i - 1]).norm();
  }
  // A closed tour of several parts returns to the first through the air.
  if (options.closed && tour.parts.size() > 1) {
    const std::int32_t from = tour.parts.back().order.front(), to = tour.parts.front().order.front();
    tour.in_air_m += (seg.clusters[from].generator - seg.clusters[to].generator).norm();
    ++tour.hops;
  }
  tour.length_m = tour.on_surface_m + tour.in_air_m;
  // The bound is of the surface legs: the gap compares those.
  tour.gap_pct = gap_to_bound_pct(bounded_m, tour.lower_bound_m);
  if (tour.parts.size() > 1) {
    tour.warnings.push_back("the mesh has " + std::to_string(tour.parts.size()) +
                            " separate parts: no geodesic joins them, so each gets its own tour, joined in part order "
                            "by hops through the air (tour.hops, tour.in_air_m)");
  }
  return tour;
}

}  // namespace coverpath
