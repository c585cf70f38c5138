#pragma once
// Capsules against a triangle mesh, exactly: an AABB tree over the triangles
// and the segment–triangle distance. The arm's links are capsules, so this is
// the collision test against the part; FCL answers the same question through
// GJK on every triangle pair its BVH leaves, several times slower. The tests
// keep FCL as the oracle.

#include "coverpath/core/tri_mesh.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace coverpath::detail {

//! Squared distance from point p to triangle t0 t1 t2 (any triangle,
//! degenerate ones included).
double point_triangle_distance_squared(const Eigen::Vector3d& p, const Eigen::Vector3d& t0, const Eigen::Vector3d& t1,
                                       const Eigen::Vector3d& t2);

//! Squared distance between segment a–b and triangle t0 t1 t2 (0 when they cross).
double segment_triangle_distance_squared(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& t0,
                                         const Eigen::Vector3d& t1, const Eigen::Vector3d& t2);

//! True when triangle t0 t1 t2 comes closer than `radius` to the axis a–b
//! within the slab between the planes through a and b normal to it: it
//! meets the flat-ended cylinder (ends included, touching by less than
//! `radius` counted as meeting, as the capsule test counts it).
bool cylinder_meets_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, const Eigen::Vector3d& t0,
                             const Eigen::Vector3d& t1, const Eigen::Vector3d& t2);

//! True when triangle t0 t1 t2 (in the box's frame) meets the axis-aligned
//! box [−half, half]: no separating axis among the box's three, the
//! triangle's normal and the nine edge–axis cross products.
bool triangle_meets_box(const Eigen::Vector3d& t0, const Eigen::Vector3d& t1, const Eigen::Vector3d& t2,
                        const Eigen::Vector3d& half);

class CapsuleMesh {
 public:
  explicit CapsuleMesh(const TriMesh& mesh);

  //! True when some triangle comes closer than `radius` to the segment a–b:
  //! the capsule of that axis and radius touches the mesh's surface.
  bool touches(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) const;

  //! True when some triangle comes inside the flat-ended cylinder of axis
  //! a–b and this radius (the nozzle), exactly: each triangle near the
  //! capsule of that axis is clipped to the cylinder's slab, and the clipped
  //! piece is pierced by the axis or has an edge closer than `radius` to it.
  bool touches_cylinder(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) const;

  //! True when some triangle meets the box of these half-extents placed by
  //! `pose` (box frame → the mesh's frame), exactly (the separating axis test).
  bool touches_box(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half) const;

  //! The distance from segment a–b to the surface, or `cap` when it is farther than that.
  double distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double cap) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    std::int32_t first = 0;  // leaf: first triangle; inner: the right child (the left one follows the node)
    std::int32_t count = 0;  // triangles in a leaf, 0 for an inner node
  };
  std::int32_t build(const TriMesh& mesh, std::vector<std::int32_t>& order, std::int32_t begin, std::int32_t end);
  template <typename Leaf>
  void visit(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const double& reach, Leaf&& leaf) const;

  std::vector<Node> nodes_;
  std::vector<Eigen::Vector3d> corners_;  // three per triangle, in the tree's leaf order
};

}  // namespace coverpath::detail
