#pragma once
//! \file read_mesh.h
//! Reading a triangle mesh from a file, with units and an optional safe repair.

#include "coverpath/core/tri_mesh.h"
#include "coverpath/io/mesh_report.h"

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace coverpath {

//! Length unit of the numbers in a mesh file.
enum class Units {
  kAuto,       //!< guess: a bounding-box diagonal above 2.0 means millimetres
  kMetres,
  kMillimetres,
  kCentimetres,
  kInches,  //!< 25.4 mm, as many CAD exports are
};

//! "auto", "m", "mm", "cm" or "in".
const char* to_string(Units units);
//! Parses the names to_string gives; throws OptionError otherwise.
Units parse_units(const std::string& text);
//! Metres per file unit (1 for kAuto, which read_mesh resolves first).
double metres_per_unit(Units units);
//! The names parse_units accepts, for option checks and messages.
const std::vector<std::string>& unit_names();

//! The file formats we read, and who parses them.
enum class MeshFormat { kStl, kPly, kObj, kOff, kThreeMf, kOther };
const char* to_string(MeshFormat format);

struct ReadOptions {
  Units units = Units::kAuto;  //!< units of the file; converted to metres
  bool repair = false;         //!< apply the safe repairs (repair_mesh) after reading
  //! Auto units: a diagonal (in file units) above this is taken as millimetres.
  double auto_mm_diagonal_threshold = 2.0;
};

//! A safe repair that was applied, with how many elements it touched.
struct RepairAction {
  std::string what;    //!< e.g. "dropped unreferenced vertices"
  std::int64_t count = 0;
};

//! The result of repair_mesh.
struct RepairResult {
  TriMesh mesh;
  std::vector<RepairAction> actions;          //!< empty when nothing was changed
  std::vector<std::int32_t> original_face;    //!< per kept face, its index in the input
  std::vector<std::int32_t> original_vertex;  //!< per kept vertex, its index in the input
};

//! Applies only the repairs that cannot change the surface: drops degenerate
//! faces (repeated corner or zero area), exact duplicate faces, and vertices
//! no face references (including those the first two leave unreferenced).
//! Everything else the report lists is left as it is.
RepairResult repair_mesh(const TriMesh& mesh);

//! Closed components whose normals point inwards (negative enclosed volume)
//! get their winding reversed, so normals point out of the material; viewpoints
//! stand on the normal side. Only when the whole mesh is consistently
//! oriented; open components are left alone. Face order is kept.
struct OrientResult {
  TriMesh mesh;
  std::int32_t flipped_components = 0;
  std::int64_t flipped_faces = 0;
};
OrientResult orient_outward(const TriMesh& mesh, bool consistently_oriented);

//! A mesh as read from a file, with everything said about it.
struct LoadedMesh {
  TriMesh mesh;                  //!< in metres; repaired when ReadOptions::repair
  std::filesystem::path path;
  MeshFormat format = MeshFormat::kOther;
  std::string reader;            //!< which library parsed it ("CGAL 5.5 ...", "Assimp ...")
  std::string sha256;            //!< of the file's bytes, lowercase hex
  std::uintmax_t file_bytes = 0;
  Units units = Units::kMetres;  //!< the units chosen (never kAuto)
  std::string units_reason;      //!< why, in words ("given", "diagonal 151.2 > 2.0: millimetres")
  double scale_to_metres = 1.0;
  MeshReport report;             //!< of the file as read, in metres
  std::vector<RepairAction> repairs;         //!< applied with ReadOptions::repair
  std::vector<std::string> notes;           //!< what the reader did (triangulation, skipped primitives)
  std::vector<std::int32_t> original_face;  //!< per mesh face, its index in the file's triangles
};

//! Reads STL (ascii, binary), PLY (ascii, binary), OBJ, OFF and 3MF.
//!
//! PLY, OFF, OBJ and STL go through CGAL's polygon-soup readers, which keep the
//! file's own vertex indexing (so unreferenced vertices can be counted) and
//! weld bit-identical STL corners (-0 = +0); 3MF and other formats go through
//! Assimp. Polygons are fan-triangulated. All components are kept.
//!
//! Throws InputError with the path and the problem in the message, and a kind
//! that tells missing / not a file / unreadable / unsupported / malformed /
//! size limit / invalid data / empty apart. Never returns a half-read mesh.
LoadedMesh read_mesh(const std::filesystem::path& path, const ReadOptions& options = {});

//! Lowercase hex SHA-256 of a file's bytes. Throws InputError if unreadable.
std::string sha256_file(const std::filesystem::path& path);

//! Lowercase hex SHA-256 of some bytes.
std::string sha256_hex(std::string_view bytes);

}  // namespace coverpath
