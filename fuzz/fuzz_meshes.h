#pragma once
//! \file fuzz_meshes.h
//! The fixed mesh that the segmentation harness reads its JSON against, shared
//! with the seed writer (tests/io/fuzz_seeds_test.cpp) so that seeds match it.

#include "coverpath/core/tri_mesh.h"

namespace coverpath::fuzz {

//! A 4 × 4 grid of squares, 1 cm on a side, each cut into two triangles: 32
//! faces, one part, in metres.
inline TriMesh segmentation_mesh() {
  constexpr int n = 4;
  constexpr double step = 0.01;
  Vertices v((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) v.row(j * (n + 1) + i) << i * step, j * step, 0.0;
  }
  Faces f(2 * n * n, 3);
  int k = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      f.row(k++) << a, b, d;
      f.row(k++) << a, d, c;
    }
  }
  return TriMesh(std::move(v), std::move(f));
}

}  // namespace coverpath::fuzz
