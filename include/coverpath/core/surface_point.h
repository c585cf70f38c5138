#pragma once
//! \file surface_point.h
//! A point on a mesh surface: a face and barycentric coordinates in its corners.

#include "coverpath/core/tri_mesh.h"

namespace coverpath {

struct SurfacePoint {
  std::int32_t face = -1;
  //! Weights of corners 0, 1, 2 of `face` (faces()(face, k)); non-negative, sum 1.
  Eigen::Vector3d barycentric = Eigen::Vector3d::Constant(1.0 / 3.0);
};

//! The 3D position of a surface point.
inline Eigen::Vector3d position(const TriMesh& mesh, const SurfacePoint& p) {
  return p.barycentric[0] * mesh.vertex(mesh.faces()(p.face, 0)) +
         p.barycentric[1] * mesh.vertex(mesh.faces()(p.face, 1)) +
         p.barycentric[2] * mesh.vertex(mesh.faces()(p.face, 2));
}

}  // namespace coverpath
