#pragma once
//! \file coverage_tour.h
//! Algorithm 1, lines 8–15: complete the generator graph with Dijkstra, solve
//! the tour, and lay its geodesic polyline on the surface.

#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/tour/tsp.h"

#include <optional>
#include <string>
#include <vector>

namespace coverpath {

//! Where an open path starts: a cluster, or the generator nearest to a point.
struct TourStart {
  std::int32_t cluster = -1;             //!< -1: use `point`, or no start at all
  std::optional<Eigen::Vector3d> point = std::nullopt;  //!< metres, in the part's frame
};

//! `--start`'s text: "12" (a cluster id) or "0.01,0.02,0.1" (a point in
//! metres). Throws OptionError, quoting the text, for anything else,
//! including a negative id and a coordinate that is not finite.
TourStart parse_tour_start(const std::string& text);

struct TourOptions {
  bool closed = true;                //!< closed tour; false: an open path
  TourStart start = {};              //!< open path: where it starts (none: the best start)
  //! TSP wall-time safety net per part (s): the search ends by its fixed
  //! work (20·n kicks) on any machine unless this cuts it first (then the
  //! tour warns, as it may differ between runs).
  double time_budget_s = 10.0;
  std::uint64_t seed = 1;
};

//! The tour over the generators of one edge-connected part of the mesh.
struct PartTour {
  std::int32_t part = 0;
  std::vector<std::int32_t> order;  //!< cluster ids in visiting order
  double length_m = 0.0;            //!< on_surface_m + in_air_m
  double on_surface_m = 0.0;        //!< the geodesic legs
  double in_air_m = 0.0;            //!< legs between generators no surface path joins, straight through the air
  std::int32_t hops = 0;            //!< those legs
  //! Held–Karp bound of the surface legs; 0 (and gap_pct 0) when the part
  //! has generators its graph cannot join, whose prohibitive costs bound nothing.
  double lower_bound_m = 0.0;
  double gap_pct = 0.0;
  std::int64_t kicks = 0;
  bool budget_hit = false;
};

struct CoverageTour {
  bool closed = true;
  std::int32_t start_cluster = -1;  //!< the open path's first cluster, when one was asked for
  std::vector<PartTour> parts;      //!< in ascending part id (the order they are joined in)
  std::vector<std::int32_t> order;  //!< all clusters: the parts' orders one after another
  //! The true total: on_surface_m + in_air_m.
  double length_m = 0.0;
  double on_surface_m = 0.0;        //!< the geodesic legs of every part
  //! Straight through the air: from each part to the next (and back to the
  //! first when closed), and any leg inside a part that no surface path joins.
  double in_air_m = 0.0;
  std::int32_t hops = 0;            //!< the legs through the air
  double lower_bound_m = 0.0;       //!< sum over the parts that have one
  double gap_pct = 0.0;             //!< 100·(their on_surface / bound − 1)
  //! The tour on the surface: points (m) with a face each lies on. Parts follow
  //! each other; `polyline_part_starts` gives the index where each part begins
  //! (no surface path joins two parts).
  std::vector<Eigen::Vector3d> polyline;
  std::vector<std::int32_t> polyline_faces;
  std::vector<std::int32_t> polyline_part_starts;
  double polyline_length_m = 0.0;   //!< sum of segment lengths within parts
  std::int64_t unreachable_pairs = 0;  //!< generator pairs of a part with no path in the graph
  std::vector<std::string> warnings;
  double seconds_dijkstra = 0.0, seconds_tsp = 0.0;
};

//! Geodesic cost matrix of one part's generators (Dijkstra over the adjacent
//! pairs), in the order of `clusters`. Unreachable pairs are +infinity.
CostMatrix generator_cost_matrix(const ClusterGeodesics& geodesics, const std::vector<std::int32_t>& clusters,
                                 std::int32_t num_clusters);

//! Plans one tour per part and its polyline. Throws OptionError for a
//! start_cluster out of range.
CoverageTour coverage_tour(const TriMesh& mesh, const Segmentation& seg, const ClusterGeodesics& geodesics,
                           const TourOptions& options = {});

}  // namespace coverpath
