// libFuzzer harness: segmentation_from_json (`plan --segmentation FILE`)
// against a fixed 32-face grid (fuzz_meshes.h).
//
// The contract checked: the file is either refused with a coverpath::Error or
// gives a segmentation with one label per face, every label naming a cluster,
// and every cluster's generator on one of its own faces with a unit normal.

#include "fuzz_meshes.h"
#include "input_file.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/segment/segmentation_io.h"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const coverpath::TriMesh mesh = coverpath::fuzz::segmentation_mesh();
  const coverpath::fuzz::InputFile file(data, size, ".json");
  coverpath::Segmentation seg;
  try {
    seg = coverpath::segmentation_from_json(file.path(), mesh);
  } catch (const coverpath::Error&) {
    return 0;
  }
  if (seg.face_cluster.size() != static_cast<std::size_t>(mesh.num_faces())) {
    coverpath::fuzz::broken("not one label per face");
  }
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  for (const std::int32_t label : seg.face_cluster) {
    if (label < 0 || label >= m) coverpath::fuzz::broken("a label names no cluster");
  }
  for (std::int32_t c = 0; c < m; ++c) {
    const coverpath::Cluster& cluster = seg.clusters[c];
    const std::int32_t f = cluster.generator_face;
    if (f < 0 || f >= mesh.num_faces() || seg.face_cluster[f] != c) {
      coverpath::fuzz::broken("a generator is not on a face of its own cluster");
    }
    if (!cluster.generator.allFinite() || !(std::abs(cluster.normal.norm() - 1.0) < 1e-6)) {
      coverpath::fuzz::broken("a generator or normal is not finite, or a normal not unit");
    }
  }
  return 0;
}
