#pragma once
//! \file cluster_geodesics.h
//! Algorithm 1, lines 1–7: exact geodesics between the generators of adjacent
//! clusters, each computed on the small patch of a cluster and its neighbours
//! instead of on the whole mesh.

#include "coverpath/core/nozzle.h"
#include "coverpath/geodesic/exact_geodesic.h"
#include "coverpath/geodesic/geodesic_kernel.h"
#include "coverpath/segment/ccvt.h"

#include <functional>
#include <vector>

namespace coverpath {

//! The geodesic between the generators of two adjacent clusters, a < b.
struct AdjacentPair {
  std::int32_t a = 0, b = 0;
  double length_m = 0.0;
  GeodesicPath path;  //!< from z_a to z_b
};

struct ClusterGeodesicsOptions {
  //! Keep, per generator, the geodesic distance to every face centroid of its
  //! patch (the coverage metrics use it).
  bool keep_patch_distances = true;
  //! Patch distances are exact up to at least this radius (the coverage
  //! metrics need r_c); beyond it they may be -1 (see crop_patches). Without
  //! keep_patch_distances it plays no part.
  double exact_radius_m = Nozzle::kDefaultRadius;
  //! Crop each patch to the faces that can carry a shortest path to an
  //! adjacent generator (or lie within exact_radius_m): a Euclidean ball around
  //! z_i whose radius is an upper bound of those geodesics. Exact, and faster.
  bool crop_patches = true;
  //! The method before pairs were measured once: every pair from both
  //! ends, each on its own patch (its cluster and the adjacent ones), the
  //! shorter kept. Never shorter than the default and about 1.6× the work on
  //! the Bunny; for comparison (bench_tour).
  bool both_ends = false;
  //! The kernel each patch is measured with; empty: coverpath's own
  //! (WavefrontGeodesic). cgal_geodesic_kernel() gives CGAL's, to compare.
  GeodesicKernelFactory kernel = {};
  //! Called, from any thread, with the fraction of clusters done.
  std::function<void(double)> on_progress = {};
};

struct ClusterGeodesics {
  std::vector<AdjacentPair> pairs;  //!< one per adjacent pair, sorted by (a, b)
  //! Per generator i: the faces of its patch (its cluster and the adjacent
  //! ones) and the geodesic distance from z_i to each face's centroid (m;
  //! -1 where unreachable inside the patch, or cropped away: then farther
  //! than ClusterGeodesicsOptions::exact_radius_m).
  std::vector<std::vector<std::int32_t>> patch_faces;
  std::vector<std::vector<float>> patch_distances;
  std::int64_t unreachable_pairs = 0;  //!< adjacent pairs with no path in either patch
  std::int64_t duplicate_faces = 0;    //!< patch faces the kernel left out: repeats of another's three corners (CGAL's: those it could not hold)
  std::int64_t patch_faces_total = 0;  //!< sum of patch sizes (before cropping)
  //! The memory of the largest single sweep (its windows and queue); at most
  //! one sweep per thread runs at a time. 0 with another kernel than the own.
  std::int64_t largest_sweep_bytes = 0;
  std::int64_t cropped_faces_total = 0;  //!< sum of the faces the exact runs actually used
  double seconds = 0.0;
};

//! One single-source exact run per cluster, from z_i to the adjacent
//! generators it measures (and, with keep_patch_distances, to every centroid
//! of its patch). Each adjacent pair is measured once, from the end that
//! sweeps less for it (the longest pairs go to the same ends), on the faces
//! of both ends' patches: V_a, V_b and all their neighbours. Parallel over
//! clusters, deterministic.
ClusterGeodesics cluster_geodesics(const TriMesh& mesh, const Segmentation& seg,
                                   const ClusterGeodesicsOptions& options = {});

//! The faces of cluster i and of its neighbours, ascending.
std::vector<std::int32_t> cluster_patch(const Segmentation& seg, std::int32_t i,
                                        const std::vector<std::vector<std::int32_t>>& faces_of_cluster);

}  // namespace coverpath
