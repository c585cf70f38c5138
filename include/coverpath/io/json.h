#pragma once
//! \file json.h
//! JSON forms of coverpath's results, as documented in docs/artifacts.md.

#include "coverpath/io/mesh_report.h"
#include "coverpath/io/read_mesh.h"

#include <nlohmann/json.hpp>

namespace coverpath {

//! JSON with keys in insertion order, so artifacts read top-down like the docs.
using Json = nlohmann::ordered_json;

//! [x, y, z].
Json json_vec3(const Eigen::Vector3d& v);
//! The defect report; lengths in metres, areas in m².
Json to_json(const MeshReport& report);
//! The `input` section: path, checksum, format, reader, units and what was repaired.
Json input_to_json(const LoadedMesh& loaded);
//! Serialises with 2-space indentation and a final newline (stable bytes).
std::string dump_json(const Json& json);

}  // namespace coverpath
