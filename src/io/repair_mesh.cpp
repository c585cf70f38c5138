#include "coverpath/io/read_mesh.h"

#include "coverpath/io/mesh_report.h"

namespace coverpath {

RepairResult repair_mesh(const TriMesh& mesh) {
  RepairResult out;
  const auto degenerate = degenerate_faces(mesh);
  const auto duplicate = duplicate_faces(mesh);

  std::int64_t dropped_degenerate = 0, dropped_duplicate = 0;
  std::vector<std::int32_t> kept;
  kept.reserve(static_cast<std::size_t>(mesh.num_faces()));
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    if (degenerate[f]) {
      ++dropped_degenerate;
    } else if (duplicate[f]) {
      ++dropped_duplicate;
    } else {
      kept.push_back(f);
    }
  }

  // Vertices referenced by a kept face, in their original order.
  std::vector<std::int32_t> new_index(static_cast<std::size_t>(mesh.num_vertices()), -1);
  for (const std::int32_t f : kept)
    for (int k = 0; k < 3; ++k) new_index[mesh.faces()(f, k)] = 0;
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    if (new_index[v] == 0) {
      new_index[v] = static_cast<std::int32_t>(out.original_vertex.size());
      out.original_vertex.push_back(v);
    }
  }
  const std::int64_t dropped_vertices = mesh.num_vertices() - static_cast<std::int64_t>(out.original_vertex.size());

  Vertices vertices(static_cast<Eigen::Index>(out.original_vertex.size()), 3);
  for (std::size_t i = 0; i < out.original_vertex.size(); ++i) {
    vertices.row(static_cast<Eigen::Index>(i)) = mesh.vertices().row(out.original_vertex[i]);
  }
  Faces faces(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t i = 0; i < kept.size(); ++i)
    for (int k = 0; k < 3; ++k) faces(static_cast<Eigen::Index>(i), k) = new_index[mesh.faces()(kept[i], k)];
  out.original_face = std::move(kept);

  if (dropped_degenerate > 0) out.actions.push_back({"dropped degenerate faces (repeated corner or zero area)", dropped_degenerate});
  if (dropped_duplicate > 0) out.actions.push_back({"dropped duplicate faces", dropped_duplicate});
  if (dropped_vertices > 0) out.actions.push_back({"dropped unreferenced vertices", dropped_vertices});
  out.mesh = TriMesh(std::move(vertices), std::move(faces));
  return out;
}

OrientResult orient_outward(const TriMesh& mesh, bool consistently_oriented) {
  OrientResult out;
  if (!consistently_oriented) {
    out.mesh = mesh;
    return out;
  }
  Faces faces = mesh.faces();
  for (const auto& component : connected_components(mesh)) {
    bool closed = true;
    double volume = 0.0;  // six times the enclosed volume, by the divergence theorem
    for (const std::int32_t f : component) {
      for (int k = 0; k < 3; ++k) closed = closed && mesh.face_neighbors()(f, k) >= 0;
      volume += mesh.vertex(faces(f, 0)).dot(mesh.vertex(faces(f, 1)).cross(mesh.vertex(faces(f, 2))));
    }
    if (!closed || !(volume < 0.0)) continue;
    for (const std::int32_t f : component) std::swap(faces(f, 1), faces(f, 2));
    ++out.flipped_components;
    out.flipped_faces += static_cast<std::int64_t>(component.size());
  }
  out.mesh = out.flipped_components > 0 ? TriMesh(mesh.vertices(), std::move(faces)) : mesh;
  return out;
}

}  // namespace coverpath
