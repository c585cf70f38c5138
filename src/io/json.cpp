#include "coverpath/io/json.h"

namespace coverpath {
Json json_vec3(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json to_json(const MeshReport& r) {
  Json j;
  j["faces"] = r.num_faces;
  j["vertices"] = r.num_vertices;
  j["unreferenced_vertices"] = r.num_unreferenced_vertices;
  j["edges"] = r.num_edges;
  j["components"] = r.num_components;
  j["largest_component_faces"] = r.largest_component_faces;
  j["boundary_edges"] = r.num_boundary_edges;
  j["boundary_loops"] = r.num_boundary_loops;
  j["nonmanifold_edges"] = r.num_nonmanifold_edges;
  j["nonmanifold_vertices"] = r.num_nonmanifold_vertices;
  j["degenerate_faces"] = r.num_degenerate_faces;
  j["repeated_index_faces"] = r.num_repeated_index_faces;
  j["duplicate_faces"] = r.num_duplicate_faces;
  j["inconsistent_edges"] = r.num_inconsistent_edges;
  j["consistently_oriented"] = r.consistently_oriented;
  j["orientable"] = r.orientable;
  j["closed"] = r.closed;
  j["manifold"] = r.manifold;
  j["euler_characteristic"] = r.euler_characteristic;
  j["genus"] = r.genus ? Json(*r.genus) : Json(nullptr);
  j["area_m2"] = r.total_area;
  j["bbox_min_m"] = json_vec3(r.bbox_min);
  j["bbox_max_m"] = json_vec3(r.bbox_max);
  j["bbox_size_m"] = json_vec3(r.bbox_max - r.bbox_min);
  j["bbox_diagonal_m"] = r.bbox_diagonal;
  j["clean"] = r.clean();
  return j;
}

Json input_to_json(const LoadedMesh& m) {
  Json j;
  j["path"] = m.path.string();
  j["sha256"] = m.sha256;
  j["bytes"] = m.file_bytes;
  j["format"] = to_string(m.format);
  j["reader"] = m.reader;
  j["units"] = to_string(m.units);
  j["units_reason"] = m.units_reason;
  j["scale_to_metres"] = m.scale_to_metres;
  j["notes"] = m.notes;
  Json repairs = Json::array();
  for (const auto& a : m.repairs) repairs.push_back({{"what", a.what}, {"count", a.count}});
  j["repairs"] = repairs;
  return j;
}

std::string dump_json(const Json& json) { return json.dump(2) + "\n"; }

}  // namespace coverpath
