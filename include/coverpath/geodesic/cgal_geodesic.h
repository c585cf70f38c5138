#pragma once
//! \file cgal_geodesic.h
//! CGAL's exact geodesics (Xin–Wang's improvement of Chen–Han), kept as the
//! oracle that coverpath's own kernel (wavefront_geodesic.h) is tested and
//! benchmarked against. Built into the separate coverpath_cgal_geodesic
//! library: CGAL's Surface_mesh and Surface_mesh_shortest_path are GPL-3, and
//! the coverpath library and CLI link no GPL code.

#include "coverpath/core/surface_point.h"
#include "coverpath/core/tri_mesh.h"
#include "coverpath/geodesic/geodesic_kernel.h"
#include "coverpath/geodesic/geodesic_path.h"

#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace coverpath {

//! Single-source exact geodesics on a fixed patch, by CGAL's
//! Surface_mesh_shortest_path: the oracle of the tests and benchmarks (GPL-3;
//! not in the library).
//!
//! \code
//! CgalGeodesic geo(mesh, patch_faces);   // builds the patch once
//! geo.set_source({face, bary});           // one sequence tree per source
//! double d = *geo.distance({other_face, other_bary});
//! \endcode
//!
//! Points are given by face id (of the full mesh) and barycentric coordinates;
//! faces outside the patch, or unreachable from the source inside it, give
//! std::nullopt. Faces of the patch that CGAL's halfedge structure cannot hold
//! (non-manifold configurations) are left out and counted.
class CgalGeodesic {
 public:
  //! `faces` empty means the whole mesh. The mesh must outlive this object.
  CgalGeodesic(const TriMesh& mesh, std::span<const std::int32_t> faces = {});
  ~CgalGeodesic();
  CgalGeodesic(CgalGeodesic&&) noexcept;
  CgalGeodesic& operator=(CgalGeodesic&&) noexcept;

  //! Replaces the source and builds its sequence tree. Throws coverpath::Error
  //! (kInternal) when the source face is not in the patch.
  void set_source(const SurfacePoint& source);
  //! Geodesic distance from the source (m).
  std::optional<double> distance(const SurfacePoint& target) const;
  //! The shortest path from the source to the target.
  std::optional<GeodesicPath> path(const SurfacePoint& target) const;
  //! Distances from the source to the centroids of `faces` (nullopt → -1).
  std::vector<double> distances_to_centroids(std::span<const std::int32_t> faces) const;

  //! Faces of the patch that could not be inserted (non-manifold).
  std::int64_t num_rejected_faces() const;
  bool contains(std::int32_t face) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

//! CGAL's kernel for cluster_geodesics (ClusterGeodesicsOptions::kernel):
//! it sweeps the whole patch whatever the stop radius and targets.
GeodesicKernelFactory cgal_geodesic_kernel();

}  // namespace coverpath
