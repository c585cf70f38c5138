#include "coverpath/core/tri_mesh.h"

#include "coverpath/core/exceptions.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace coverpath {
namespace {

// Adjacency must be symmetric and agree with the edge table for any mesh.
void expect_consistent_adjacency(const TriMesh& mesh) {
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::int32_t e = mesh.face_edges()(f, k);
      const auto a = mesh.faces()(f, k), b = mesh.faces()(f, (k + 1) % 3);
      EXPECT_EQ(mesh.edge_vertices()(e, 0), std::min(a, b));
      EXPECT_EQ(mesh.edge_vertices()(e, 1), std::max(a, b));
      const std::int32_t g = mesh.face_neighbors()(f, k);
      if (g < 0) continue;
      bool back = false;
      for (int j = 0; j < 3; ++j) back = back || (mesh.face_neighbors()(g, j) == f && mesh.face_edges()(g, j) == e);
      EXPECT_TRUE(back) << "face " << f << " sees " << g << " but not the other way";
    }
  }
  std::size_t incidences = 0;
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    for (const std::int32_t f : mesh.vertex_faces().row(v)) {
      EXPECT_TRUE(mesh.faces()(f, 0) == v || mesh.faces()(f, 1) == v || mesh.faces()(f, 2) == v);
      ++incidences;
    }
  }
  EXPECT_EQ(incidences, static_cast<std::size_t>(3 * mesh.num_faces()));
}

TEST(TriMesh, CubeGeometryAndAdjacency) {
  const TriMesh cube = test::make_cube(2.0);
  EXPECT_EQ(cube.num_faces(), 12);
  EXPECT_EQ(cube.num_edges(), 18);
  EXPECT_NEAR(cube.total_area(), 24.0, 1e-12);
  EXPECT_NEAR(cube.diagonal(), 2.0 * std::sqrt(3.0), 1e-12);
  expect_consistent_adjacency(cube);
  for (std::int32_t f = 0; f < cube.num_faces(); ++f) {
    EXPECT_NEAR(cube.normal(f).norm(), 1.0, 1e-12);
    // Outward: the normal points away from the cube's centre.
    EXPECT_GT(cube.normal(f).dot(cube.centroid(f) - Eigen::Vector3d(1, 1, 1)), 0.0);
    for (int k = 0; k < 3; ++k) EXPECT_GE(cube.face_neighbors()(f, k), 0);
  }
}

TEST(TriMesh, GridBoundaryHasNoNeighbours) {
  const TriMesh grid = test::make_grid(4);
  expect_consistent_adjacency(grid);
  int boundary = 0;
  for (std::int32_t f = 0; f < grid.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) boundary += grid.face_neighbors()(f, k) < 0;
  EXPECT_EQ(boundary, 16);
  EXPECT_NEAR(grid.total_area(), 1.0, 1e-12);
}

TEST(TriMesh, IcosphereIsClosedAndConsistent) {
  const TriMesh sphere = test::make_icosphere(3);
  EXPECT_EQ(sphere.num_faces(), 1280);
  expect_consistent_adjacency(sphere);
  EXPECT_NEAR(sphere.total_area(), 4 * M_PI, 0.05 * 4 * M_PI);
}

TEST(TriMesh, UnreferencedVerticesStayOutOfTheBox) {
  Vertices v(4, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 100, 100, 100;
  Faces f(1, 3);
  f << 0, 1, 2;
  const TriMesh mesh(v, f);
  EXPECT_NEAR(mesh.diagonal(), std::sqrt(2.0), 1e-12);
  EXPECT_TRUE(mesh.vertex_faces().row(3).empty());
}

TEST(TriMesh, RejectsOutOfRangeIndex) {
  Vertices v(3, 3);
  v.setZero();
  Faces f(1, 3);
  f << 0, 1, 3;
  try {
    TriMesh mesh(v, f);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidMesh);
    EXPECT_NE(std::string(e.what()).find("vertex 3"), std::string::npos);
  }
}

TEST(TriMesh, RejectsNonFiniteCoordinates) {
  Vertices v(3, 3);
  v << 0, 0, 0, 1, 0, 0, 0, std::numeric_limits<double>::quiet_NaN(), 0;
  Faces f(1, 3);
  f << 0, 1, 2;
  EXPECT_THROW(TriMesh(v, f), Error);
  v(2, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(TriMesh(v, f), Error);
}

TEST(TriMesh, RepeatedCornerIsNotItsOwnNeighbour) {
  Vertices v(3, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Faces f(2, 3);
  f << 0, 1, 2, 0, 0, 1;
  const TriMesh mesh(v, f);
  for (int k = 0; k < 3; ++k) EXPECT_NE(mesh.face_neighbors()(1, k), 1);
}

}  // namespace
}  // namespace coverpath
