#pragma once
//! \file baseline.h
//! The random-viewpoint baseline the paper compares against (Jing et al.,
//! CASE 2017, the paper's [17]): candidate viewpoints sampled uniformly by area
//! on the surface (each with its face's normal and the same standoff), the
//! faces each one covers by the same geodesic r_c rule as ours, and a greedy
//! set cover picking a given number of them.

#include "coverpath/core/nozzle.h"
#include "coverpath/core/surface_point.h"
#include "coverpath/geodesic/exact_geodesic.h"
#include "coverpath/metrics/coverage.h"
#include "coverpath/segment/ccvt.h"

#include <cstdint>
#include <vector>

namespace coverpath {

struct BaselineOptions {
  std::int32_t viewpoints = 0;      //!< how many to pick (the paper: ours, or 3× ours)
  double radius_m = Nozzle::kDefaultRadius;  //!< r_c
  std::int32_t candidates_per_viewpoint = 5;     //!< candidates sampled = this × viewpoints
  std::uint64_t seed = 1;
};

struct Baseline {
  std::vector<SurfacePoint> viewpoints;   //!< the picked candidates, in picking order
  std::vector<std::int32_t> counts;       //!< per face, picked viewpoints covering it
  CoverageMetrics coverage;
  //! Cluster criteria for comparison with Table I: every face belongs to the
  //! nearest picked viewpoint (Euclidean, to its centroid), and a viewpoint's
  //! normal is its face's normal (the baseline aims along it).
  SegmentationMetrics clusters;
  std::int64_t candidates = 0;
  double seconds = 0.0;
};

//! Deterministic for a seed (parallel over candidates). Throws OptionError for
//! a non-positive count or radius.
Baseline random_viewpoint_baseline(const TriMesh& mesh, const BaselineOptions& options);

}  // namespace coverpath
