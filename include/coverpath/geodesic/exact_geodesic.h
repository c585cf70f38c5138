#pragma once
//! \file exact_geodesic.h
//! Exact geodesic distances and shortest paths on a triangle mesh, or on a
//! patch of it (a subset of its faces). Backend: CGAL's Surface_mesh_shortest_path
//! (Xin–Wang's improvement of Chen–Han), kept inside one translation unit.

#include "coverpath/core/surface_point.h"
#include "coverpath/core/tri_mesh.h"

#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace coverpath {

//! A shortest path on the surface, from the source to a target.
struct GeodesicPath {
  std::vector<Eigen::Vector3d> points;  //!< source first, target last (m)
  std::vector<std::int32_t> faces;      //!< per point, a mesh face it lies on
  double length = 0.0;                  //!< sum of segment lengths (m)
};

//! Single-source exact geodesics on a fixed patch.
//!
//! \code
//! ExactGeodesic geo(mesh, patch_faces);   // builds the patch once
//! geo.set_source({face, bary});           // one sequence tree per source
//! double d = *geo.distance({other_face, other_bary});
//! \endcode
//!
//! Points are given by face id (of the full mesh) and barycentric coordinates;
//! faces outside the patch, or unreachable from the source inside it, give
//! std::nullopt. Faces of the patch that CGAL's halfedge structure cannot hold
//! (non-manifold configurations) are left out and counted.
class ExactGeodesic {
 public:
  //! `faces` empty means the whole mesh. The mesh must outlive this object.
  ExactGeodesic(const TriMesh& mesh, std::span<const std::int32_t> faces = {});
  ~ExactGeodesic();
  ExactGeodesic(ExactGeodesic&&) noexcept;
  ExactGeodesic& operator=(ExactGeodesic&&) noexcept;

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

//! The faces whose centroid lies within geodesic distance r of a surface
//! point, ascending, with those distances.
struct GeodesicDisc {
  std::vector<std::int32_t> faces;
  std::vector<float> distances;  //!< (m), per face
};

//! Exact: measured on the patch of faces a geodesic no longer than r can
//! cross, grown edge to edge from the point's face through the faces that
//! meet the ball of radius r. Empty when CGAL cannot hold the point's face.
GeodesicDisc geodesic_disc(const TriMesh& mesh, const SurfacePoint& point, double radius_m);

//! geodesic_disc(...).faces.
std::vector<std::int32_t> faces_within(const TriMesh& mesh, const SurfacePoint& point, double radius_m);

//! Discs of many points, as parallel lists (the layout coverage_counts and
//! delivered_counts take). Parallel, deterministic.
struct GeodesicDiscs {
  std::vector<std::vector<std::int32_t>> faces;
  std::vector<std::vector<float>> distances;
};
GeodesicDiscs geodesic_discs(const TriMesh& mesh, std::span<const SurfacePoint> points, double radius_m);
//! The same with a radius per point (radii.size() == points.size()).
GeodesicDiscs geodesic_discs(const TriMesh& mesh, std::span<const SurfacePoint> points, std::span<const double> radii_m);
//! Appends `more`'s discs after `to`'s.
void append(GeodesicDiscs& to, GeodesicDiscs&& more);

}  // namespace coverpath
