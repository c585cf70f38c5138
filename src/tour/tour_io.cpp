#include "coverpath/tour/tour_io.h"

#include "../io/detail/binary_out.h"

namespace coverpath {

Json tour_to_json(const CoverageTour& tour, const ClusterGeodesics& g, const TourOptions& options,
                  std::span<const std::int32_t> original_face) {
  Json j;
  j["order"] = tour.order;
  j["closed"] = tour.closed;
  j["length_m"] = tour.length_m;
  j["on_surface_m"] = tour.on_surface_m;
  j["in_air_m"] = tour.in_air_m;
  j["hops"] = tour.hops;
  j["lower_bound_m"] = tour.lower_bound_m;
  j["gap_pct"] = tour.gap_pct;
  j["parameters"] = {{"closed", options.closed},
                     {"start_cluster", tour.start_cluster},
                     {"time_budget_s", options.time_budget_s},
                     {"seed", options.seed}};
  Json parts = Json::array();
  for (const PartTour& p : tour.parts) {
    parts.push_back({{"part", p.part},
                     {"order", p.order},
                     {"length_m", p.length_m},
                     {"on_surface_m", p.on_surface_m},
                     {"in_air_m", p.in_air_m},
                     {"hops", p.hops},
                     {"lower_bound_m", p.lower_bound_m},
                     {"gap_pct", p.gap_pct},
                     {"kicks", p.kicks},
                     {"budget_hit", p.budget_hit}});
  }
  j["parts"] = std::move(parts);
  Json polyline = Json::array();
  for (const auto& p : tour.polyline) polyline.push_back(json_vec3(p));
  j["polyline"] = std::move(polyline);
  if (original_face.empty()) {
    j["polyline_faces"] = tour.polyline_faces;
  } else {
    std::vector<std::int32_t> faces;
    for (const auto f : tour.polyline_faces) faces.push_back(f < 0 ? -1 : original_face[f]);
    j["polyline_faces"] = std::move(faces);
  }
  j["polyline_part_starts"] = tour.polyline_part_starts;
  j["polyline_length_m"] = tour.polyline_length_m;
  Json pairs = Json::array();
  for (const AdjacentPair& p : g.pairs) pairs.push_back({{"a", p.a}, {"b", p.b}, {"length_m", p.length_m}});
  j["adjacent_pairs"] = std::move(pairs);
  j["unreachable_pairs"] = tour.unreachable_pairs;
  j["warnings"] = tour.warnings;
  return j;
}

std::string tour_ply(const CoverageTour& tour) {
  std::vector<std::pair<std::int32_t, std::int32_t>> edges;
  for (std::size_t p = 0; p < tour.polyline_part_starts.size(); ++p) {
    const auto begin = tour.polyline_part_starts[p];
    const auto end = p + 1 < tour.polyline_part_starts.size() ? tour.polyline_part_starts[p + 1]
                                                              : static_cast<std::int32_t>(tour.polyline.size());
    for (std::int32_t i = begin + 1; i < end; ++i) edges.emplace_back(i - 1, i);
  }
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment coverpath path.ply: the coverage tour on the surface\n"
                    "element vertex " + std::to_string(tour.polyline.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement edge " +
                    std::to_string(edges.size()) + "\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  auto put = [&](auto value) { detail::append_binary(out, value); };
  for (const auto& p : tour.polyline) {
    put(static_cast<float>(p.x()));
    put(static_cast<float>(p.y()));
    put(static_cast<float>(p.z()));
  }
  for (const auto& [a, b] : edges) {
    put(a);
    put(b);
  }
  return out;
}

}  // namespace coverpath
