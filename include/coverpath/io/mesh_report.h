#pragma once
//! \file mesh_report.h
//! What is wrong (or right) with a mesh, as facts a user can check.

#include "coverpath/core/tri_mesh.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace coverpath {

//! The defect report of a triangle mesh. Counts are of the mesh as given;
//! nothing is repaired here (see repair_mesh).
//!
//! Definitions (docs/io.md):
//! - components: faces connected through shared vertices;
//! - boundary edge: an edge with one incident face; boundary loops are the
//!   connected components of the boundary-edge graph;
//! - non-manifold edge: more than two incident faces;
//! - non-manifold vertex: its incident faces form more than one fan, i.e. more
//!   than one group connected through edges at that vertex (a "bow tie");
//! - degenerate face: a repeated corner index, or zero area (≤ 1e-14·d², d the
//!   bounding-box diagonal, so float noise on collinear corners counts too);
//! - duplicate face: same three vertices as an earlier face, in any order;
//! - inconsistently oriented edge: a two-face edge both faces traverse in the
//!   same direction;
//! - closed: no boundary and no non-manifold edge;
//! - genus: (2 - χ)/2, given for a closed, manifold, orientable single component.
struct MeshReport {
  std::int64_t num_faces = 0;
  std::int64_t num_vertices = 0;
  std::int64_t num_unreferenced_vertices = 0;
  std::int64_t num_edges = 0;
  std::int64_t num_components = 0;
  std::int64_t largest_component_faces = 0;
  std::int64_t num_boundary_edges = 0;
  std::int64_t num_boundary_loops = 0;
  std::int64_t num_nonmanifold_edges = 0;
  std::int64_t num_nonmanifold_vertices = 0;
  std::int64_t num_degenerate_faces = 0;     //!< repeated index or zero area
  std::int64_t num_repeated_index_faces = 0; //!< subset of the above
  std::int64_t num_duplicate_faces = 0;
  std::int64_t num_inconsistent_edges = 0;
  bool consistently_oriented = true;
  //! Some flipping of faces makes the winding consistent (false for a Möbius
  //! strip or Klein bottle); true whenever consistently_oriented.
  bool orientable = true;
  bool closed = false;
  bool manifold = false;                      //!< no non-manifold edge or vertex
  std::int64_t euler_characteristic = 0;      //!< V - E + F over referenced vertices
  std::optional<std::int64_t> genus;          //!< closed, manifold, orientable, one component
  double total_area = 0.0;                    //!< in the mesh's units, squared
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max = Eigen::Vector3d::Zero();
  double bbox_diagonal = 0.0;

  //! True when nothing above asks for attention.
  bool clean() const {
    return num_unreferenced_vertices == 0 && num_boundary_edges == 0 && num_nonmanifold_edges == 0 &&
           num_nonmanifold_vertices == 0 && num_degenerate_faces == 0 && num_duplicate_faces == 0 &&
           consistently_oriented;
  }
};

//! Faces grouped per connected component (through shared vertices), largest
//! first; ties broken by the smallest face id, so the order is deterministic.
std::vector<std::vector<std::int32_t>> connected_components(const TriMesh& mesh);

//! Computes the full defect report. O(F log F), parallel where it pays.
MeshReport analyze_mesh(const TriMesh& mesh);

//! Which faces report.num_degenerate_faces counts (repeated index or zero area).
std::vector<bool> degenerate_faces(const TriMesh& mesh);
//! Which faces repeat an earlier face's vertex set (the first copy is not marked).
std::vector<bool> duplicate_faces(const TriMesh& mesh);

}  // namespace coverpath
