#include "coverpath/geodesic/exact_geodesic.h"

#include "coverpath/core/exceptions.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>
#include <vector>

namespace coverpath {

GeodesicDisc geodesic_disc(const TriMesh& mesh, const SurfacePoint& point, double radius_m) {
  // A geodesic no longer than r stays in the ball of radius r around its
  // source, so it only crosses faces that meet the ball, edge to edge from the
  // source's face: grow that patch, then measure exactly on it.
  const Eigen::Vector3d p = position(mesh, point);
  auto meets_ball = [&](std::int32_t f) {
    double reach = 0.0;
    for (int k = 0; k < 3; ++k) reach = std::max(reach, (mesh.vertex(mesh.faces()(f, k)) - mesh.centroid(f)).norm());
    return (mesh.centroid(f) - p).norm() <= radius_m + reach;
  };
  std::vector<std::int32_t> patch{point.face};
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(mesh.num_faces()), 0);
  seen[point.face] = 1;
  for (std::size_t at = 0; at < patch.size(); ++at) {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t g = mesh.face_neighbors()(patch[at], k);
      if (g < 0 || seen[g]) continue;
      seen[g] = 1;
      if (meets_ball(g)) patch.push_back(g);
    }
  }
  std::sort(patch.begin(), patch.end());
  WavefrontGeodesic geo(mesh, patch);
  GeodesicDisc out;
  geo.set_source(point, radius_m);
  const std::vector<double> d = geo.distances_to_centroids(patch);
  for (std::size_t k = 0; k < patch.size(); ++k) {
    if (d[k] >= 0.0 && d[k] <= radius_m) {
      out.faces.push_back(patch[k]);
      out.distances.push_back(static_cast<float>(d[k]));
    }
  }
  return out;
}

std::vector<std::int32_t> faces_within(const TriMesh& mesh, const SurfacePoint& point, double radius_m) {
  return geodesic_disc(mesh, point, radius_m).faces;
}

GeodesicDiscs geodesic_discs(const TriMesh& mesh, std::span<const SurfacePoint> points, double radius_m) {
  const std::vector<double> radii(points.size(), radius_m);
  return geodesic_discs(mesh, points, radii);
}

GeodesicDiscs geodesic_discs(const TriMesh& mesh, std::span<const SurfacePoint> points, std::span<const double> radii_m) {
  if (radii_m.size() != points.size()) {
    throw Error(ErrorKind::kInternal, "geodesic_discs: " + std::to_string(radii_m.size()) + " radii for " +
                                          std::to_string(points.size()) + " points");
  }
  GeodesicDiscs out;
  out.faces.resize(points.size());
  out.distances.resize(points.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 4), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      GeodesicDisc disc = geodesic_disc(mesh, points[i], radii_m[i]);
      out.faces[i] = std::move(disc.faces);
      out.distances[i] = std::move(disc.distances);
    }
  });
  return out;
}

void append(GeodesicDiscs& to, GeodesicDiscs&& more) {
  for (auto& f : more.faces) to.faces.push_back(std::move(f));
  for (auto& d : more.distances) to.distances.push_back(std::move(d));
}

}  // namespace coverpath
