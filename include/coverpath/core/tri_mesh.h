#pragma once
//! \file tri_mesh.h
//! The triangle mesh every stage reads: positions and triangles, plus the
//! geometry and connectivity that the pipeline needs, computed once.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace coverpath {

//! #V by 3 vertex positions, metres once loaded through io::read_mesh.
using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
//! #F by 3 vertex indices per triangle, counter-clockwise seen from outside.
using Faces = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
//! #F by 3 (or #V by 3) per-element vectors.
using Vectors3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
//! What TriMesh::vertices() and faces() give: the mesh's positions and
//! triangles where they are stored, which need not be the mesh's own memory.
using VerticesView = Eigen::Map<const Vertices>;
using FacesView = Eigen::Map<const Faces>;

//! Compressed rows: the items of row r are items[offsets[r] .. offsets[r+1]).
struct Csr {
  std::vector<std::int32_t> offsets;  //!< rows + 1 entries
  std::vector<std::int32_t> items;

  std::span<const std::int32_t> row(std::int32_t r) const {
    return {items.data() + offsets[r], items.data() + offsets[r + 1]};
  }
  std::int32_t num_rows() const { return static_cast<std::int32_t>(offsets.size()) - 1; }
};

//! An immutable triangle mesh with its derived data.
//!
//! Corner k of face f and corner (k+1)%3 span edge `face_edges()(f, k)`; the
//! face across that edge is `face_neighbors()(f, k)`, or -1 where the edge is a
//! boundary edge or is shared by more than two faces (non-manifold). Vertices
//! that no face references are kept (the report counts them); they take no part
//! in the bounding box, area or adjacency.
//!
//! Copies share one immutable store, so copying a mesh costs nothing.
class TriMesh {
 public:
  TriMesh();
  //! Builds the derived data. Throws coverpath::Error (kInvalidMesh) when an
  //! index is out of range or a referenced coordinate is not finite.
  TriMesh(Vertices vertices, Faces faces);
  //! The same on positions and triangles stored elsewhere, which the mesh
  //! reads in place and does not copy: `owner` keeps them alive, and they
  //! must not change, for as long as any copy of the mesh lives (the Python
  //! bindings hand numpy arrays over this way).
  TriMesh(VerticesView vertices, FacesView faces, std::shared_ptr<const void> owner);

  VerticesView vertices() const { return d_->vertices_; }
  FacesView faces() const { return d_->faces_; }
  std::int32_t num_vertices() const { return static_cast<std::int32_t>(d_->vertices_.rows()); }
  std::int32_t num_faces() const { return static_cast<std::int32_t>(d_->faces_.rows()); }
  std::int32_t num_edges() const { return static_cast<std::int32_t>(d_->edge_vertices_.rows()); }
  bool empty() const { return d_->faces_.rows() == 0; }

  Eigen::Vector3d vertex(std::int32_t v) const { return d_->vertices_.row(v).transpose(); }
  Eigen::Vector3d centroid(std::int32_t f) const { return d_->face_centroids_.row(f).transpose(); }
  Eigen::Vector3d normal(std::int32_t f) const { return d_->face_normals_.row(f).transpose(); }

  //! #F face areas (m²).
  const Eigen::VectorXd& face_areas() const { return d_->face_areas_; }
  //! #F by 3 unit normals (right-hand rule on the corner order); zero for zero-area faces.
  const Vectors3& face_normals() const { return d_->face_normals_; }
  //! #F by 3 face centroids.
  const Vectors3& face_centroids() const { return d_->face_centroids_; }
  //! #E by 2 undirected edges, smaller vertex index first.
  const Eigen::Matrix<std::int32_t, Eigen::Dynamic, 2, Eigen::RowMajor>& edge_vertices() const {
    return d_->edge_vertices_;
  }
  //! #F by 3 edge ids per face corner (edge from corner k to corner k+1).
  const Faces& face_edges() const { return d_->face_edges_; }
  //! #F by 3 face across each edge, -1 on boundary or non-manifold edges.
  const Faces& face_neighbors() const { return d_->face_neighbors_; }
  //! Faces incident to each edge (#E rows).
  const Csr& edge_faces() const { return d_->edge_faces_; }
  //! Faces incident to each vertex (#V rows; empty for unreferenced vertices).
  const Csr& vertex_faces() const { return d_->vertex_faces_; }

  //! Box over referenced vertices (empty box for an empty mesh).
  const Eigen::AlignedBox3d& bounding_box() const { return d_->bbox_; }
  //! Length of the bounding-box diagonal.
  double diagonal() const { return d_->bbox_.isEmpty() ? 0.0 : d_->bbox_.diagonal().norm(); }
  //! Sum of face areas (m²).
  double total_area() const { return d_->total_area_; }

 private:
  struct Data {
    std::shared_ptr<const void> owner_;  //!< keeps outside storage alive (null: the own matrices below)
    Vertices own_vertices_;
    Faces own_faces_;
    VerticesView vertices_{nullptr, 0, 3};
    FacesView faces_{nullptr, 0, 3};
    Eigen::VectorXd face_areas_;
    Vectors3 face_normals_;
    Vectors3 face_centroids_;
    Eigen::Matrix<std::int32_t, Eigen::Dynamic, 2, Eigen::RowMajor> edge_vertices_;
    Faces face_edges_;
    Faces face_neighbors_;
    Csr edge_faces_;
    Csr vertex_faces_;
    Eigen::AlignedBox3d bbox_;
    double total_area_ = 0.0;

    void view(const double* vertices, Eigen::Index num_vertices, const std::int32_t* faces, Eigen::Index num_faces);
    void build();  //!< the derived data from vertices_ and faces_
  };
  std::shared_ptr<const Data> d_;
};

}  // namespace coverpath
