#pragma once
//! \file geodesic_kernel.h
//! The exact single-source geodesic kernel that cluster_geodesics runs on each
//! patch. coverpath's own (WavefrontGeodesic) unless another is given: CGAL's,
//! for comparison, from the separate coverpath_cgal_geodesic library
//! (cgal_geodesic.h; GPL-3, so never in the default library or CLI).

#include "coverpath/core/surface_point.h"
#include "coverpath/core/tri_mesh.h"
#include "coverpath/geodesic/geodesic_path.h"

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace coverpath {

class GeodesicKernel {
 public:
  virtual ~GeodesicKernel() = default;
  //! Distances from `source`, exact at least up to `stop_radius_m` and at
  //! every one of `targets` (a kernel may sweep farther).
  virtual void set_source(const SurfacePoint& source, double stop_radius_m, std::span<const SurfacePoint> targets) = 0;
  virtual std::optional<double> distance(const SurfacePoint& target) const = 0;
  virtual std::optional<GeodesicPath> path(const SurfacePoint& target) const = 0;
  //! -1 where none is known.
  virtual std::vector<double> distances_to_centroids(std::span<const std::int32_t> faces) const = 0;
  //! Patch faces it sweeps no field across: repeats of another face (the own
  //! kernel), or faces its halfedge structure cannot hold (CGAL's).
  virtual std::int64_t faces_left_out() const = 0;
};

//! Makes a kernel for a patch (`faces` of `mesh`; empty: the whole mesh).
using GeodesicKernelFactory =
    std::function<std::unique_ptr<GeodesicKernel>(const TriMesh& mesh, std::span<const std::int32_t> faces)>;

}  // namespace coverpath
