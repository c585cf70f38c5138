#include "polygon_soup.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/version.h>

#include <stdexcept>
#include <string>

// Debian's Assimp 5.2 is built with ASSIMP_BUILD_DEBUG, so its internal
// checks (ai_assert) call Assimp::aiAssertViolation, which prints and aborts
// the process: a damaged 3MF would take the planner down. This definition
// takes the place of the library's (the dynamic linker binds the first
// definition it meets, and libcoverpath loads before libassimp), and throws
// instead; read_mesh turns that into an InputError naming the file. Assimp
// 5.2 has no setAiAssertHandler to do this through. The fuzz harness of 3MF
// (fuzz/corpus/3mf/regression-*) checks that it holds.
namespace Assimp {
void aiAssertViolation(const char* failed_expression, const char* file, int line) {
  throw std::runtime_error(std::string("Assimp's check '") + failed_expression + "' failed (" + file + ":" +
                           std::to_string(line) + ")");
}
}  // namespace Assimp

namespace coverpath::detail {

bool assimp_supports(const std::filesystem::path& path) {
  Assimp::Importer importer;
  return importer.IsExtensionSupported(path.extension().string());
}

bool read_assimp(const std::filesystem::path& path, PolygonSoup& soup, std::string& error) {
  Assimp::Importer importer;
  // Pre-transforming flattens the node hierarchy (3MF build items carry
  // transforms); vertices are not joined, so the file's own indexing stays.
  const aiScene* scene = importer.ReadFile(
      path.string(), aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure);
  if (scene == nullptr) {
    error = importer.GetErrorString();
    return false;
  }
  std::int64_t skipped = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const auto base = static_cast<std::int64_t>(soup.points.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      soup.points.push_back({p.x, p.y, p.z});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices < 3) {
        ++skipped;
        continue;
      }
      std::vector<std::int64_t> poly(face.mIndices, face.mIndices + face.mNumIndices);
      for (auto& i : poly) i += base;
      soup.polygons.push_back(std::move(poly));
    }
  }
  if (skipped > 0) {
    soup.notes.push_back("ignored " + std::to_string(skipped) + " point or line primitives");
  }
  soup.reader = "Assimp " + std::to_string(aiGetVersionMajor()) + "." + std::to_string(aiGetVersionMinor()) +
                "." + std::to_string(aiGetVersionPatch());
  return true;
}

}  // namespace coverpath::detail
