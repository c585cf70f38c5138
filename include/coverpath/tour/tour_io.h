#pragma once
//! \file tour_io.h
//! The tour artifacts: path.json and path.ply (docs/artifacts.md).

#include "coverpath/io/json.h"
#include "coverpath/tour/coverage_tour.h"

#include <span>
#include <string>

namespace coverpath {

//! path.json; `original_face` maps mesh faces to file faces (empty: identity).
Json tour_to_json(const CoverageTour& tour, const ClusterGeodesics& geodesics, const TourOptions& options,
                  std::span<const std::int32_t> original_face = {});

//! path.ply: the polyline as vertices and edges (no edge joins two parts).
std::string tour_ply(const CoverageTour& tour);

}  // namespace coverpath
