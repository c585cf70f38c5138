#pragma once
//! \file wavefront_geodesic.h
//! coverpath's own exact geodesic kernel: windows of the distance field swept
//! over a patch of the mesh from one source, in order of distance (Chen–Han
//! windows with Xin–Wang's filter), with an optional stop radius. No CGAL:
//! CGAL's Surface_mesh_shortest_path stays the tests' oracle.
//!
//! Robust to what scans and exports carry: duplicate faces are dropped
//! (counted), zero-area faces take no part in the sweep but are answered from
//! their edges, an edge shared by three or more faces passes the wavefront
//! into every one of them, and boundary, saddle and non-manifold vertices
//! re-emit it. Nothing recurses.

#include "coverpath/core/surface_point.h"
#include "coverpath/core/tri_mesh.h"
#include "coverpath/geodesic/geodesic_path.h"

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

namespace coverpath {

//! What one sweep did.
struct WavefrontStats {
  std::int64_t windows = 0;         //!< windows created (kept after the filter and the trimming)
  std::int64_t filtered = 0;        //!< windows the filter dropped
  std::int64_t vertex_sources = 0;  //!< vertices that re-emitted the wavefront
  std::size_t bytes = 0;            //!< memory held by the sweep's windows and queue
};

//! Single-source exact geodesics on a fixed patch.
//!
//! \code
//! WavefrontGeodesic geo(mesh, patch_faces);
//! geo.set_source({face, bary}, 0.01);        // exact up to 1 cm, then stops
//! std::optional<double> d = geo.distance({other_face, other_bary});
//! \endcode
class WavefrontGeodesic {
 public:
  //! `faces` empty means the whole mesh. The mesh must outlive this object.
  explicit WavefrontGeodesic(const TriMesh& mesh, std::span<const std::int32_t> faces = {});
  //! Hands the sweep's buffers to the next object this thread makes.
  ~WavefrontGeodesic();
  WavefrontGeodesic(const WavefrontGeodesic&) = default;
  WavefrontGeodesic& operator=(const WavefrontGeodesic&) = default;

  //! Sweeps from `source` (a point of a patch face, also on an edge or a
  //! vertex) until every point nearer than `stop_radius_m` is settled, and
  //! every one of `targets` too. Throws coverpath::Error (kInternal) when
  //! the face is not in the patch.
  void set_source(const SurfacePoint& source, double stop_radius_m = std::numeric_limits<double>::infinity(),
                  std::span<const SurfacePoint> targets = {});

  //! Geodesic distance from the source (m); nullopt outside the patch, where
  //! no path inside the patch leads, or beyond what the sweep settled (the
  //! stop radius, or farther when targets were given).
  std::optional<double> distance(const SurfacePoint& target) const;
  //! The shortest path from the source to the target, as distance() finds
  //! it: source first, a point on each edge crossed and each vertex passed.
  std::optional<GeodesicPath> path(const SurfacePoint& target) const;
  //! Distances to the centroids of `faces` (-1: as nullopt above).
  std::vector<double> distances_to_centroids(std::span<const std::int32_t> faces) const;
  //! Distance to a mesh vertex of the patch (-1: as nullopt above).
  double vertex_distance(std::int32_t mesh_vertex) const;

  bool contains(std::int32_t face) const;
  //! Patch faces that repeat another's three vertices (answered as that one).
  std::int64_t num_duplicate_faces() const { return duplicates_; }
  //! Patch faces of (nearly) zero area (answered from their edges).
  std::int64_t num_degenerate_faces() const { return degenerate_; }
  const WavefrontStats& stats() const { return stats_; }

 private:
  struct Edge {
    std::int32_t v[2];
    double length;
    std::int32_t first_face, num_faces;  // into edge_face_
  };
  struct Face {
    std::int32_t v[3];  // local vertices, the mesh's corner order
    std::int32_t e[3];  // local edge from corner k to k + 1
    std::int32_t twin;  // itself, or the face it duplicates; -1: degenerate
    double apex[3][2];  // the corner off edge k, in edge k's frame (y > 0)
  };
  // The distance field beyond one edge, entering one face: the unfolded
  // source (sx, sy) in the edge's frame (x along the edge from its v[0], the
  // face on +y), the interval [b0, b1] of the edge it lights, and the
  // distance σ already travelled to that (pseudo-)source.
  struct Window {
    double sx, sy, b0, b1, sigma, min_d;
    std::int32_t edge, face;
    std::int32_t next;  // the next window on the same edge, -1 at the end
    std::int32_t parent;  // the window it came through, -1 the source, -2 - v vertex v re-emitting
    std::int32_t from;    // the face it crossed to reach the edge
    bool done;            // propagated
  };

  std::int32_t local_face(std::int32_t mesh_face) const;
  std::int32_t local_vertex(std::int32_t mesh_vertex) const;
  // The local face a mesh face is answered in (its twin when it repeats one;
  // itself when degenerate); -1 outside the patch.
  std::int32_t swept_face(std::int32_t mesh_face) const;
  // Whether a distance is one the sweep settled (reached, and within what it swept).
  bool answered(double d) const;
  // The third vertex of face f, seen from edge e: (x, y) with y > 0.
  void third_vertex(std::int32_t e, std::int32_t f, double& x, double& y, std::int32_t& local) const;
  // A point's (x along edge e from its v[0], distance from the edge's line).
  Eigen::Vector2d in_edge_frame(std::int32_t e, const Eigen::Vector3d& p) const;
  Eigen::Vector3d on_edge(std::int32_t e, double x) const;
  // The field of a point source at p (already σ away) across edge e, into
  // each of the edge's faces but `not_into`.
  void emit_point(const Eigen::Vector3d& p, double sigma, std::int32_t e, std::int32_t from, std::int32_t parent,
                  std::span<const std::int32_t> not_into);
  // `via`: how v is reached, encoded as Window::parent.
  void relax_vertex(std::int32_t v, double d, std::int32_t via);
  // The entry of edge_face_ for face f of edge e.
  std::size_t side(std::int32_t e, std::int32_t f) const;
  void add_window(Window w);
  void propagate(std::int32_t window);
  void emit_from_vertex(std::int32_t v);
  // How a point is reached: `kind` as Window::parent, and the point the
  // straight line to that (pseudo-)source starts from.
  struct Via {
    std::int32_t kind = -1;
    Eigen::Vector3d at = Eigen::Vector3d::Zero();
  };
  double distance_in_face(std::int32_t f, const Eigen::Vector3d& q, Via* via = nullptr) const;
  double distance_on_edge(std::int32_t e, double x, Via* via = nullptr) const;

  const TriMesh* mesh_;
  std::vector<std::int32_t> mesh_faces_;     // local face → mesh face (ascending)
  std::vector<std::int32_t> mesh_vertices_;  // local vertex → mesh vertex (in the order the faces meet them)
  std::vector<Face> faces_;
  std::vector<Edge> edges_;
  std::vector<std::int32_t> edge_face_;      // faces of each edge that take part in the sweep
  std::vector<std::int32_t> vertex_face_offsets_, vertex_faces_;
  std::vector<std::uint8_t> emits_;          // per vertex: saddle, boundary or non-manifold
  std::int64_t duplicates_ = 0, degenerate_ = 0;

  // The sweep.
  Eigen::Vector3d source_point_ = Eigen::Vector3d::Zero();
  std::int32_t source_vertex_ = -1;        // the source sits on this vertex
  std::vector<std::int32_t> source_faces_;  // local faces that contain the source
  double prune_ = 0.0;    // windows and vertices beyond this are not swept
  double settled_ = 0.0;  // every distance up to this is exact
  std::vector<double> vertex_d_;
  std::vector<std::int32_t> vertex_via_;
  std::vector<Window> windows_;
  // Per side of an edge (an entry of edge_face_: the face the windows
  // enter), its last live window; windows cut to nothing leave the list.
  std::vector<std::int32_t> side_head_;
  struct Event {
    double key;
    std::int32_t id;  // >= 0: window; else vertex -2 - id
    bool operator>(const Event& o) const { return key != o.key ? key > o.key : id > o.id; }
  };
  std::vector<Event> heap_;
  // add_window's scratch: what is left of the new window, and how the old ones give way.
  struct Trim {
    std::int32_t window;
    int count;
    std::array<std::pair<double, double>, 3> pieces;
  };
  std::vector<std::pair<double, double>> scratch_pieces_;
  std::vector<Trim> scratch_trims_;
  // The largest buffers of the last sweep on this thread, kept for the next
  // object: growing them afresh for every disc faults every page in again.
  struct Spare {
    std::vector<Window> windows;
    std::vector<Event> heap;
  };
  static Spare& spare();
  WavefrontStats stats_;
  bool has_source_ = false;
};

}  // namespace coverpath
