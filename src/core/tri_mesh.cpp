#include "coverpath/core/tri_mesh.h"

#include "coverpath/core/exceptions.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <cmath>
#include <new>
#include <string>
#include <utility>

namespace coverpath {
namespace {

// Builds rows -> items from (row, item) pairs given row sizes; items keep the
// order in which `emit` produces them, so the result is deterministic.
template <typename Emit>
Csr build_csr(std::int32_t num_rows, std::size_t num_items, Emit emit) {
  Csr csr;
  csr.offsets.assign(static_cast<std::size_t>(num_rows) + 1, 0);
  emit([&](std::int32_t row, std::int32_t) { ++csr.offsets[static_cast<std::size_t>(row) + 1]; });
  for (std::size_t r = 0; r < static_cast<std::size_t>(num_rows); ++r) csr.offsets[r + 1] += csr.offsets[r];
  csr.items.resize(num_items);
  std::vector<std::int32_t> fill(csr.offsets.begin(), csr.offsets.end() - 1);
  emit([&](std::int32_t row, std::int32_t item) { csr.items[static_cast<std::size_t>(fill[row]++)] = item; });
  return csr;
}

}  // namespace

TriMesh::TriMesh() {
  static const std::shared_ptr<const Data> empty = std::make_shared<const Data>();
  d_ = empty;
}

TriMesh::TriMesh(Vertices vertices, Faces faces) {
  auto d = std::make_shared<Data>();
  d->own_vertices_ = std::move(vertices);
  d->own_faces_ = std::move(faces);
  d->view(d->own_vertices_.data(), d->own_vertices_.rows(), d->own_faces_.data(), d->own_faces_.rows());
  d->build();
  d_ = std::move(d);
}

TriMesh::TriMesh(VerticesView vertices, FacesView faces, std::shared_ptr<const void> owner) {
  auto d = std::make_shared<Data>();
  d->owner_ = std::move(owner);
  d->view(vertices.data(), vertices.rows(), faces.data(), faces.rows());
  d->build();
  d_ = std::move(d);
}

void TriMesh::Data::view(const double* vertices, Eigen::Index num_vertices, const std::int32_t* faces,
                         Eigen::Index num_faces) {
  // A Map is re-pointed by constructing it again in place (Eigen's idiom).
  new (&vertices_) VerticesView(vertices, num_vertices, 3);
  new (&faces_) FacesView(faces, num_faces, 3);
}

void TriMesh::Data::build() {
  const auto nv = static_cast<std::int32_t>(vertices_.rows());
  const auto nf = static_cast<std::int32_t>(faces_.rows());
  auto vertex = [&](std::int32_t v) -> Eigen::Vector3d { return vertices_.row(v).transpose(); };

  for (std::int32_t v = 0; v < nv; ++v) {
    if (!vertices_.row(v).allFinite()) {
      throw Error(ErrorKind::kInvalidMesh,
                  "vertex " + std::to_string(v) + " has a non-finite coordinate (NaN or Inf)");
    }
  }
  for (std::int32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t v = faces_(f, k);
      if (v < 0 || v >= nv) {
        throw Error(ErrorKind::kInvalidMesh,
                    "face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                        ", but there are only " + std::to_string(nv) + " vertices");
      }
    }
  }

  // Per-face geometry.
  face_areas_.resize(nf);
  face_normals_.resize(nf, 3);
  face_centroids_.resize(nf, 3);
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, nf, 4096), [&](const auto& range) {
    for (std::int32_t f = range.begin(); f != range.end(); ++f) {
      const Eigen::Vector3d a = vertex(faces_(f, 0));
      const Eigen::Vector3d b = vertex(faces_(f, 1));
      const Eigen::Vector3d c = vertex(faces_(f, 2));
      const Eigen::Vector3d cross = (b - a).cross(c - a);
      const double twice_area = cross.norm();
      face_areas_[f] = 0.5 * twice_area;
      const Eigen::Vector3d n = twice_area > 0.0 ? Eigen::Vector3d(cross / twice_area) : Eigen::Vector3d::Zero();
      face_normals_.row(f) = n.transpose();
      face_centroids_.row(f) = ((a + b + c) / 3.0).transpose();
    }
  });
  total_area_ = face_areas_.sum();

  // Vertex-face incidence, also telling which vertices are referenced.
  vertex_faces_ = build_csr(nv, static_cast<std::size_t>(nf) * 3, [&](auto&& add) {
    for (std::int32_t f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) add(faces_(f, k), f);
  });
  bbox_.setEmpty();
  for (std::int32_t v = 0; v < nv; ++v) {
    if (vertex_faces_.offsets[v + 1] > vertex_faces_.offsets[v]) bbox_.extend(vertex(v));
  }

  // Undirected edges: sort the 3F half-edges by their vertex pair.
  std::vector<std::pair<std::uint64_t, std::int32_t>> half(static_cast<std::size_t>(nf) * 3);
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, nf, 4096), [&](const auto& range) {
    for (std::int32_t f = range.begin(); f != range.end(); ++f) {
      for (int k = 0; k < 3; ++k) {
        auto a = static_cast<std::uint64_t>(faces_(f, k));
        auto b = static_cast<std::uint64_t>(faces_(f, (k + 1) % 3));
        if (a > b) std::swap(a, b);
        half[static_cast<std::size_t>(f) * 3 + k] = {(a << 32) | b, f * 3 + k};
      }
    }
  });
  tbb::parallel_sort(half.begin(), half.end());

  face_edges_.resize(nf, 3);
  std::vector<std::int32_t> edge_start;
  edge_start.reserve(half.size() / 2 + 1);
  for (std::size_t i = 0; i < half.size(); ++i) {
    if (i == 0 || half[i].first != half[i - 1].first) edge_start.push_back(static_cast<std::int32_t>(i));
    const std::int32_t corner = half[i].second;
    face_edges_(corner / 3, corner % 3) = static_cast<std::int32_t>(edge_start.size()) - 1;
  }
  const auto ne = static_cast<std::int32_t>(edge_start.size());
  edge_start.push_back(static_cast<std::int32_t>(half.size()));
  edge_vertices_.resize(ne, 2);
  edge_faces_.offsets = edge_start;
  edge_faces_.items.resize(half.size());
  for (std::int32_t e = 0; e < ne; ++e) {
    const std::uint64_t key = half[static_cast<std::size_t>(edge_start[e])].first;
    edge_vertices_(e, 0) = static_cast<std::int32_t>(key >> 32);
    edge_vertices_(e, 1) = static_cast<std::int32_t>(key & 0xffffffffu);
    for (std::int32_t i = edge_start[e]; i < edge_start[e + 1]; ++i) {
      edge_faces_.items[static_cast<std::size_t>(i)] = half[static_cast<std::size_t>(i)].second / 3;
    }
  }

  face_neighbors_.setConstant(nf, 3, -1);
  for (std::int32_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const auto incident = edge_faces_.row(face_edges_(f, k));
      // A face with a repeated corner can meet itself across an edge: not a neighbour.
      if (incident.size() == 2 && incident[0] != incident[1]) {
        face_neighbors_(f, k) = incident[0] == f ? incident[1] : incident[0];
      }
    }
  }
}

}  // namespace coverpath
