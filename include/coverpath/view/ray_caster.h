#pragma once
//! \file ray_caster.h
//! Ray casting against a mesh, for self-occlusion and jet visibility.
//! Backend: Embree 3 (Debian's libembree-dev), wrapped once here; Embree's
//! errors become coverpath::Error. Embree works in single precision: hits are
//! exact to about 1e-7 of the mesh's extent.

#include "coverpath/core/tri_mesh.h"

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace coverpath {

//! The first surface a ray meets.
struct RayHit {
  bool hit = false;
  double distance = 0.0;  //!< along the unit direction (m)
  std::int32_t face = -1;
};

//! A segment to test for a clear line of sight.
struct Segment {
  Eigen::Vector3d from = Eigen::Vector3d::Zero();
  Eigen::Vector3d to = Eigen::Vector3d::Zero();
};

//! A BVH over the mesh, built once; queries are thread-safe.
class RayCaster {
 public:
  //! Builds the scene. Throws coverpath::Error (kInternal) if Embree fails.
  explicit RayCaster(const TriMesh& mesh);
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;

  //! First hit of origin + t·direction for t in [t_min, t_max]; direction unit.
  RayHit first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min = 0.0,
                   double t_max = 1e30) const;
  //! True when something lies on origin + t·direction, t in [t_min, t_max].
  bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min, double t_max) const;
  //! How many times the ray origin + t·direction, t > 0, crosses the mesh
  //! (for inside tests on closed meshes: odd means inside).
  std::int32_t crossings(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const;
  //! Per segment, 1 when the mesh blocks it (its end points excluded by
  //! `end_gap_m` at both ends). Parallel, in Embree's stream mode.
  std::vector<std::uint8_t> occluded(std::span<const Segment> segments, double end_gap_m = 0.0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coverpath
