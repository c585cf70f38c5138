// libFuzzer harness: read_mesh on one file format (COVERPATH_FUZZ_EXTENSION),
// then the safe repair and the outward orientation on what it read.
//
// The contract checked: the reader either throws a coverpath::Error (any other
// exception escapes and is a finding) or returns a non-empty mesh in metres
// whose corners index its vertices and whose coordinates are finite, with one
// file-face index per face.

#include "input_file.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"

#include <cmath>

#ifndef COVERPATH_FUZZ_EXTENSION
#error "COVERPATH_FUZZ_EXTENSION names the format, e.g. \".ply\""
#endif

namespace {

void check_mesh(const coverpath::TriMesh& mesh) {
  if (mesh.empty()) coverpath::fuzz::broken("an empty mesh was returned");
  if (!mesh.vertices().allFinite()) coverpath::fuzz::broken("a coordinate is not finite");
  if (mesh.faces().minCoeff() < 0 || mesh.faces().maxCoeff() >= mesh.num_vertices()) {
    coverpath::fuzz::broken("a corner indexes no vertex");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const coverpath::fuzz::InputFile file(data, size, COVERPATH_FUZZ_EXTENSION);
  coverpath::LoadedMesh loaded;
  try {
    loaded = coverpath::read_mesh(file.path());
  } catch (const coverpath::Error&) {
    return 0;  // refused with a message: the contract holds
  }
  check_mesh(loaded.mesh);
  if (loaded.original_face.size() != static_cast<std::size_t>(loaded.mesh.num_faces())) {
    coverpath::fuzz::broken("original_face does not have one entry per face");
  }
  if (!(loaded.scale_to_metres > 0.0) || loaded.units == coverpath::Units::kAuto) {
    coverpath::fuzz::broken("the units were left unresolved");
  }
  const coverpath::RepairResult repaired = coverpath::repair_mesh(loaded.mesh);
  if (repaired.mesh.empty()) return 0;  // every face was degenerate: callers refuse this
  check_mesh(repaired.mesh);
  const coverpath::OrientResult oriented =
      coverpath::orient_outward(repaired.mesh, loaded.report.consistently_oriented);
  if (oriented.mesh.num_faces() != repaired.mesh.num_faces()) {
    coverpath::fuzz::broken("orient_outward changed the face count");
  }
  return 0;
}
