#pragma once
//! \file json.h
//! JSON forms of coverpath's results, as documented in docs/artifacts.md.

#include "coverpath/io/mesh_report.h"
#include "coverpath/io/read_mesh.h"

#include <nlohmann/json.hpp>

namespace coverpath {

//! The defect report; lengths in metres, areas in m².
nlohmann::json to_json(const MeshReport& report);
//! The `input` section: path, checksum, format, reader, units and what was repaired.
nlohmann::json input_to_json(const LoadedMesh& loaded);
//! Serialises with 2-space indentation and a final newline (stable bytes).
std::string dump_json(const nlohmann::json& json);

}  // namespace coverpath
