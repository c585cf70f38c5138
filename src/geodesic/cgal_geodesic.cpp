// CGAL's exact geodesics, the oracle (see cgal_geodesic.h); the only
// translation unit that includes CGAL's shortest-path headers.
#include "coverpath/geodesic/cgal_geodesic.h"

#include "coverpath/core/exceptions.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_shortest_path.h>

#include <array>
#include <unordered_map>

namespace coverpath {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
using Traits = CGAL::Surface_mesh_shortest_path_traits<Kernel, Mesh>;
using ShortestPath = CGAL::Surface_mesh_shortest_path<Traits>;
using Bary = Traits::Barycentric_coordinates;

}  // namespace

struct CgalGeodesic::Impl {
  const TriMesh* mesh = nullptr;
  Mesh patch;
  std::vector<Mesh::Face_index> to_patch;      // mesh face -> patch face (or null)
  std::vector<std::int32_t> to_mesh;           // patch face -> mesh face
  // CGAL orders a face's barycentrics from source(halfedge(f)); corner[pf][k]
  // is our corner index at CGAL's position k (faces may be inserted flipped).
  std::vector<std::array<std::uint8_t, 3>> corner;
  std::int64_t rejected = 0;
  std::unique_ptr<ShortestPath> paths;
  bool has_source = false;

  Bary to_cgal(const SurfacePoint& p) const {
    const auto& c = corner[to_patch[p.face]];
    return {p.barycentric[c[0]], p.barycentric[c[1]], p.barycentric[c[2]]};
  }
  bool in_patch(std::int32_t face) const {
    return face >= 0 && face < mesh->num_faces() && to_patch[face] != Mesh::null_face();
  }
  std::int32_t mesh_face(Mesh::Face_index f) const { return f == Mesh::null_face() ? -1 : to_mesh[f.idx()]; }
};

CgalGeodesic::CgalGeodesic(const TriMesh& mesh, std::span<const std::int32_t> faces) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.mesh = &mesh;
  s.to_patch.assign(static_cast<std::size_t>(mesh.num_faces()), Mesh::null_face());
  std::vector<std::int32_t> all;
  if (faces.empty()) {
    all.resize(static_cast<std::size_t>(mesh.num_faces()));
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) all[f] = f;
    faces = all;
  }
  // Geodesics do not depend on winding, but a halfedge structure needs it
  // consistent: orient the patch by breadth-first search over shared edges,
  // flipping faces as needed (a non-orientable patch keeps some rejects).
  std::unordered_map<std::int32_t, std::int32_t> local;
  local.reserve(faces.size());
  for (std::size_t k = 0; k < faces.size(); ++k) local.emplace(faces[k], static_cast<std::int32_t>(k));
  std::vector<signed char> flip(faces.size(), -1);
  std::vector<std::int32_t> order;
  order.reserve(faces.size());
  auto forward = [&](std::int32_t f, int k) { return mesh.faces()(f, k) < mesh.faces()(f, (k + 1) % 3); };
  for (std::size_t seed = 0; seed < faces.size(); ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    order.push_back(static_cast<std::int32_t>(seed));
    for (std::size_t q = order.size() - 1; q < order.size(); ++q) {
      const std::int32_t f = faces[order[q]];
      for (int k = 0; k < 3; ++k) {
        const std::int32_t e = mesh.face_edges()(f, k);
        const auto incident = mesh.edge_faces().row(e);
        if (incident.size() != 2) continue;
        const std::int32_t g = incident[0] == f ? incident[1] : incident[0];
        const auto it = local.find(g);
        if (g == f || it == local.end() || flip[it->second] >= 0) continue;
        int j = 0;
        while (j < 3 && mesh.face_edges()(g, j) != e) ++j;
        // g must run the shared edge against f's (oriented) direction.
        const bool f_dir = forward(f, k) != (flip[order[q]] == 1);
        flip[it->second] = static_cast<signed char>(forward(g, j) == f_dir ? 1 : 0);
        order.push_back(it->second);
      }
    }
  }
  std::unordered_map<std::int32_t, Mesh::Vertex_index> vertex;
  vertex.reserve(faces.size());
  auto patch_vertex = [&](std::int32_t v) {
    auto [it, added] = vertex.try_emplace(v);
    if (added) it->second = s.patch.add_vertex(Kernel::Point_3(mesh.vertices()(v, 0), mesh.vertices()(v, 1), mesh.vertices()(v, 2)));
    return it->second;
  };
  for (const std::int32_t k : order) {
    const std::int32_t f = faces[k];
    const std::array<std::uint8_t, 3> corners = flip[k] == 1 ? std::array<std::uint8_t, 3>{0, 2, 1}
                                                             : std::array<std::uint8_t, 3>{0, 1, 2};
    Mesh::Vertex_index v[3];
    for (int c = 0; c < 3; ++c) v[c] = patch_vertex(mesh.faces()(f, corners[c]));
    const Mesh::Face_index pf =
        (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) ? Mesh::null_face() : s.patch.add_face(v[0], v[1], v[2]);
    if (pf == Mesh::null_face()) {
      ++s.rejected;
      continue;
    }
    s.to_patch[f] = pf;
    if (s.to_mesh.size() <= pf.idx()) {
      s.to_mesh.resize(pf.idx() + 1, -1);
      s.corner.resize(pf.idx() + 1);
    }
    s.to_mesh[pf.idx()] = f;
    const Mesh::Vertex_index first = s.patch.source(s.patch.halfedge(pf));
    const int r = first == v[0] ? 0 : first == v[1] ? 1 : 2;
    for (int c = 0; c < 3; ++c) s.corner[pf.idx()][c] = corners[(r + c) % 3];
  }
  s.paths = std::make_unique<ShortestPath>(s.patch);
}

CgalGeodesic::~CgalGeodesic() = default;
CgalGeodesic::CgalGeodesic(CgalGeodesic&&) noexcept = default;
CgalGeodesic& CgalGeodesic::operator=(CgalGeodesic&&) noexcept = default;

void CgalGeodesic::set_source(const SurfacePoint& source) {
  Impl& s = *impl_;
  if (!s.in_patch(source.face)) {
    throw Error(ErrorKind::kInternal, "CgalGeodesic: source face " + std::to_string(source.face) + " is not in the patch");
  }
  s.paths->remove_all_source_points();
  s.paths->add_source_point(s.to_patch[source.face], s.to_cgal(source));
  s.paths->build_sequence_tree();
  s.has_source = true;
}

std::optional<double> CgalGeodesic::distance(const SurfacePoint& target) const {
  const Impl& s = *impl_;
  if (!s.has_source || !s.in_patch(target.face)) return std::nullopt;
  const auto result = s.paths->shortest_distance_to_source_points(s.to_patch[target.face], s.to_cgal(target));
  if (result.first < 0) return std::nullopt;
  return result.first;
}

std::optional<GeodesicPath> CgalGeodesic::path(const SurfacePoint& target) const {
  const Impl& s = *impl_;
  if (!s.has_source || !s.in_patch(target.face)) return std::nullopt;
  // CGAL visits from the target back to the source; the visitor records each
  // point with a face it lies on.
  struct Visitor {
    const Impl& s;
    GeodesicPath& out;
    void add(const Kernel::Point_3& p, std::int32_t face) {
      out.points.emplace_back(p.x(), p.y(), p.z());
      out.faces.push_back(face);
    }
    void operator()(Mesh::Halfedge_index h, Kernel::FT t) {
      Mesh::Face_index f = s.patch.face(h);
      if (f == Mesh::null_face()) f = s.patch.face(s.patch.opposite(h));
      add(s.paths->point(h, t), s.mesh_face(f));
    }
    void operator()(Mesh::Vertex_index v) {
      Mesh::Face_index f = Mesh::null_face();
      for (const auto h : CGAL::halfedges_around_target(s.patch.halfedge(v), s.patch)) {
        if ((f = s.patch.face(h)) != Mesh::null_face()) break;
      }
      add(s.paths->point(v), s.mesh_face(f));
    }
    void operator()(Mesh::Face_index f, Bary b) { add(s.paths->point(f, b), s.mesh_face(f)); }
  };
  GeodesicPath out;
  Visitor visitor{s, out};
  const auto result = s.paths->shortest_path_sequence_to_source_points(s.to_patch[target.face], s.to_cgal(target), visitor);
  if (result.first < 0) return std::nullopt;
  std::reverse(out.points.begin(), out.points.end());
  std::reverse(out.faces.begin(), out.faces.end());
  for (std::size_t i = 1; i < out.points.size(); ++i) out.length += (out.points[i] - out.points[i - 1]).norm();
  return out;
}

std::vector<double> CgalGeodesic::distances_to_centroids(std::span<const std::int32_t> faces) const {
  std::vector<double> out(faces.size(), -1.0);
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (const auto d = distance({faces[i], Eigen::Vector3d::Constant(1.0 / 3.0)})) out[i] = *d;
  }
  return out;
}

std::int64_t CgalGeodesic::num_rejected_faces() const { return impl_->rejected; }
bool CgalGeodesic::contains(std::int32_t face) const { return impl_->in_patch(face); }

namespace {

class CgalKernel final : public GeodesicKernel {
 public:
  CgalKernel(const TriMesh& mesh, std::span<const std::int32_t> faces) : geo_(mesh, faces) {}
  void set_source(const SurfacePoint& source, double, std::span<const SurfacePoint>) override {
    if (geo_.contains(source.face)) {
      geo_.set_source(source);
      has_source_ = true;
    }
  }
  std::optional<double> distance(const SurfacePoint& t) const override {
    return has_source_ ? geo_.distance(t) : std::nullopt;
  }
  std::optional<GeodesicPath> path(const SurfacePoint& t) const override {
    return has_source_ ? geo_.path(t) : std::nullopt;
  }
  std::vector<double> distances_to_centroids(std::span<const std::int32_t> faces) const override {
    return has_source_ ? geo_.distances_to_centroids(faces) : std::vector<double>(faces.size(), -1.0);
  }
  std::int64_t faces_left_out() const override { return geo_.num_rejected_faces(); }

 private:
  CgalGeodesic geo_;
  bool has_source_ = false;  // a source face CGAL could not hold: nothing is reached
};

}  // namespace

GeodesicKernelFactory cgal_geodesic_kernel() {
  return [](const TriMesh& mesh, std::span<const std::int32_t> faces) -> std::unique_ptr<GeodesicKernel> {
    return std::make_unique<CgalKernel>(mesh, faces);
  };
}

}  // namespace coverpath
