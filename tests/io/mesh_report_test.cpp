#include "coverpath/io/mesh_report.h"

#include "coverpath/io/read_mesh.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <cmath>

namespace coverpath {
namespace {

TEST(MeshReport, ClosedCube) {
  const MeshReport r = analyze_mesh(test::make_cube());
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.consistently_oriented);
  EXPECT_EQ(r.euler_characteristic, 2);
  ASSERT_TRUE(r.genus.has_value());
  EXPECT_EQ(*r.genus, 0);
  EXPECT_TRUE(r.clean());
}

TEST(MeshReport, OpenGridHasOneBoundaryLoop) {
  const MeshReport r = analyze_mesh(test::make_grid(5));
  EXPECT_FALSE(r.closed);
  EXPECT_EQ(r.num_boundary_edges, 20);
  EXPECT_EQ(r.num_boundary_loops, 1);
  EXPECT_EQ(r.euler_characteristic, 1);
  EXPECT_FALSE(r.genus.has_value());
}

TEST(MeshReport, TwoComponentsLargestFirst) {
  const TriMesh two = test::concatenate(test::make_cube(), test::make_icosphere(1));
  const MeshReport r = analyze_mesh(two);
  EXPECT_EQ(r.num_components, 2);
  EXPECT_EQ(r.largest_component_faces, 80);
  const auto components = connected_components(two);
  ASSERT_EQ(components.size(), 2u);
  EXPECT_EQ(components[0].size(), 80u);
  EXPECT_EQ(components[0].front(), 12);
  EXPECT_FALSE(r.genus.has_value());
}

TEST(MeshReport, FlippedFaceMakesThreeInconsistentEdges) {
  const TriMesh cube = test::make_cube();
  Faces f = cube.faces();
  std::swap(f(0, 1), f(0, 2));
  const MeshReport r = analyze_mesh(TriMesh(cube.vertices(), f));
  EXPECT_FALSE(r.consistently_oriented);
  EXPECT_EQ(r.num_inconsistent_edges, 3);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.orientable);  // flipping the face back fixes it
  EXPECT_EQ(r.genus, 0);
}

TEST(MeshReport, MoebiusStripIsNotOrientable) {
  // A strip of 2n triangles whose ends are glued with a half twist.
  const int n = 8;
  Vertices v(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    for (int s = 0; s < 2; ++s) {
      const double w = s == 0 ? -0.2 : 0.2;
      v.row(2 * i + s) << (1 + w * std::cos(t / 2)) * std::cos(t), (1 + w * std::cos(t / 2)) * std::sin(t),
          w * std::sin(t / 2);
    }
  }
  Faces f(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    int a = 2 * i, b = 2 * i + 1, c = 2 * (i + 1), d = 2 * (i + 1) + 1;
    if (i == n - 1) {
      c = 1;  // the twist swaps the two sides
      d = 0;
    }
    f.row(2 * i) << a, c, b;
    f.row(2 * i + 1) << b, c, d;
  }
  const MeshReport r = analyze_mesh(TriMesh(v, f));
  EXPECT_FALSE(r.orientable);
  EXPECT_FALSE(r.consistently_oriented);
  EXPECT_EQ(r.num_boundary_loops, 1);
}

TEST(MeshReport, BowTieVertexIsNonManifold) {
  // Two triangles meeting only at vertex 0.
  Vertices v(5, 3);
  v << 0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0;
  Faces f(2, 3);
  f << 0, 1, 2, 0, 3, 4;
  const MeshReport r = analyze_mesh(TriMesh(v, f));
  EXPECT_EQ(r.num_nonmanifold_vertices, 1);
  EXPECT_EQ(r.num_nonmanifold_edges, 0);
  EXPECT_EQ(r.num_components, 1);  // connected through the shared vertex
  EXPECT_FALSE(r.manifold);
}

TEST(MeshReport, DuplicateFaceMakesNonManifoldEdges) {
  const TriMesh cube = test::make_cube();
  Faces f(13, 3);
  f << cube.faces(), cube.faces().row(4);
  const MeshReport r = analyze_mesh(TriMesh(cube.vertices(), f));
  EXPECT_EQ(r.num_duplicate_faces, 1);
  EXPECT_EQ(r.num_nonmanifold_edges, 3);
  EXPECT_FALSE(r.closed);
}

TEST(MeshReport, DegenerateAndUnreferenced) {
  Vertices v(6, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 9, 9, 9, 0.5, 0, 0;
  Faces f(3, 3);
  f << 0, 1, 2,  // fine
      0, 1, 1,   // repeated corner
      0, 5, 1;   // collinear: zero area
  const MeshReport r = analyze_mesh(TriMesh(v, f));
  EXPECT_EQ(r.num_degenerate_faces, 2);
  EXPECT_EQ(r.num_repeated_index_faces, 1);
  EXPECT_EQ(r.num_unreferenced_vertices, 2);  // vertices 3 and 4
}

// Unreferenced vertices are no part of the surface: a closed cube with a
// stray vertex is still a sphere (χ = 2, genus 0).
TEST(MeshReport, StrayVerticesLeaveTheEulerCharacteristicAlone) {
  const TriMesh cube = test::make_cube();
  Vertices v(cube.num_vertices() + 2, 3);
  v.topRows(cube.num_vertices()) = cube.vertices();
  v.bottomRows(2) << 5, 5, 5, 6, 6, 6;
  const MeshReport r = analyze_mesh(TriMesh(v, cube.faces()));
  EXPECT_EQ(r.num_unreferenced_vertices, 2);
  EXPECT_EQ(r.euler_characteristic, 2);
  ASSERT_TRUE(r.genus.has_value());
  EXPECT_EQ(*r.genus, 0);
}

TEST(Repair, DropsOnlyWhatIsSafe) {
  const TriMesh cube = test::make_cube();
  Vertices v(10, 3);
  v << cube.vertices(), 5, 5, 5, 0.5, 0, 0;
  Faces f(15, 3);
  f << cube.faces(), cube.faces().row(3), 0, 0, 1, 0, 9, 1;
  const TriMesh dirty(v, f);
  const RepairResult fixed = repair_mesh(dirty);
  EXPECT_EQ(fixed.mesh.num_faces(), 12);
  EXPECT_EQ(fixed.mesh.num_vertices(), 8);
  EXPECT_TRUE(analyze_mesh(fixed.mesh).clean());
  ASSERT_EQ(fixed.actions.size(), 3u);
  EXPECT_EQ(fixed.actions[0].count, 2);  // degenerate
  EXPECT_EQ(fixed.actions[1].count, 1);  // duplicate
  EXPECT_EQ(fixed.actions[2].count, 2);  // unreferenced (8 and 9)
  for (std::int32_t i = 0; i < 12; ++i) EXPECT_EQ(fixed.original_face[i], i);
  // A clean mesh is left alone.
  EXPECT_TRUE(repair_mesh(cube).actions.empty());
}

// Only a closed component encloses a volume, so only a closed one that winds
// inwards is turned out; an open one (a shell without its lid) is left as
// the file has it, whatever its signed volume says.
TEST(Repair, TurnsOutOnlyClosedInwardComponents) {
  const TriMesh cube = test::make_cube();
  Faces inward = cube.faces();
  for (Eigen::Index f = 0; f < inward.rows(); ++f) std::swap(inward(f, 1), inward(f, 2));
  const TriMesh closed_in(cube.vertices(), inward);
  // The same box without two of its faces (one side), far away.
  Faces open_faces(10, 3);
  for (Eigen::Index f = 0, k = 0; f < inward.rows(); ++f) {
    if (f == 4 || f == 5) continue;
    open_faces.row(k++) = inward.row(f);
  }
  const TriMesh open_in(cube.vertices().rowwise() + Eigen::RowVector3d(5, 0, 0), open_faces);
  const TriMesh both = test::concatenate(closed_in, open_in);
  const OrientResult r = orient_outward(both, true);
  EXPECT_EQ(r.flipped_components, 1);
  EXPECT_EQ(r.flipped_faces, 12);
  for (Eigen::Index f = 0; f < 12; ++f) EXPECT_EQ(r.mesh.faces().row(f), cube.faces().row(f)) << f;
  for (Eigen::Index f = 12; f < 22; ++f) EXPECT_EQ(r.mesh.faces().row(f), both.faces().row(f)) << f;
}

TEST(Repair, KeepsInconsistentOrientationAsIs) {
  const TriMesh cube = test::make_cube();
  Faces f = cube.faces();
  std::swap(f(0, 1), f(0, 2));
  const RepairResult fixed = repair_mesh(TriMesh(cube.vertices(), f));
  EXPECT_TRUE(fixed.actions.empty());
  EXPECT_EQ(analyze_mesh(fixed.mesh).num_inconsistent_edges, 3);
}

}  // namespace
}  // namespace coverpath
