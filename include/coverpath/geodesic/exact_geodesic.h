#pragma once
//! \file exact_geodesic.h
//! Exact geodesic discs: the faces within geodesic distance r of surface
//! points, by coverpath's own kernel (wavefront_geodesic.h).

#include "coverpath/core/surface_point.h"
#include "coverpath/core/tri_mesh.h"
#include "coverpath/geodesic/geodesic_path.h"
#include "coverpath/geodesic/wavefront_geodesic.h"

#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace coverpath {

//! The faces whose centroid lies within geodesic distance r of a surface
//! point, ascending, with those distances.
struct GeodesicDisc {
  std::vector<std::int32_t> faces;
  std::vector<float> distances;  //!< (m), per face
};

//! Exact: swept on the patch of faces a geodesic no longer than r can
//! cross (grown edge to edge from the point's face through the faces that
//! meet the ball of radius r), and no farther than r.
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
