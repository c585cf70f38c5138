#pragma once
//! \file coverage.h
//! The paper's coverage criteria (§III-A, Table I): which share of the surface
//! lies within geodesic distance r_c of a generator (coverage), of two or more
//! (overlap). Area-weighted, with face-count versions.

#include "coverpath/core/tri_mesh.h"

#include <cstdint>
#include <span>
#include <vector>

namespace coverpath {

struct CoverageMetrics {
  double coverage_pct = 0.0;        //!< area within r_c of ≥ 1 generator, % of the surface
  double overlap_pct = 0.0;         //!< area within r_c of ≥ 2 generators
  double coverage_faces_pct = 0.0;  //!< the same by face count
  double overlap_faces_pct = 0.0;
  std::int64_t viewpoints = 0;      //!< generators (or baseline viewpoints) counted
};

//! Per face, how many generators reach its centroid within `radius_m`:
//! `faces[i]` and `distances[i]` list generator i's faces and the geodesic
//! distances to their centroids (negative: unknown, farther than the radius).
//! Throws Error (kInternal) when the lists differ in length or a generator
//! lists a face twice or out of range: either would count as false overlap.
std::vector<std::int32_t> coverage_counts(std::int32_t num_faces, std::span<const std::vector<std::int32_t>> faces,
                                          std::span<const std::vector<float>> distances, double radius_m);

//! Coverage and overlap from per-face counts (a face counts whole), as raw
//! shares: nothing is clamped. Throws Error (kInternal) when `counts` does not
//! have one entry per face, or on an over-count (coverage above 100 %, or
//! overlap above coverage), which only a bug upstream can produce.
CoverageMetrics coverage_metrics(const TriMesh& mesh, std::span<const std::int32_t> counts, std::int64_t viewpoints);

}  // namespace coverpath
