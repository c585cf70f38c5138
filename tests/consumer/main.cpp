// Reads a mesh through the installed library and prints its face count.
#include <coverpath/io/read_mesh.h>
#include <coverpath/version.h>

#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer MESH\n");
    return 2;
  }
  const coverpath::LoadedMesh loaded = coverpath::read_mesh(argv[1]);
  std::printf("coverpath %s: %d faces\n", coverpath::kVersion, loaded.mesh.num_faces());
  return loaded.mesh.num_faces() > 0 ? 0 : 1;
}
