#include "coverpath/io/read_mesh.h"

#include "coverpath/core/exceptions.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <cstring>
#include <functional>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

struct FormatCase {
  const char* name;
  const char* file;
  std::function<void(const fs::path&, const TriMesh&)> write;
  friend void PrintTo(const FormatCase& c, std::ostream* os) { *os << c.name; }
};

class ReadEveryFormat : public ::testing::TestWithParam<FormatCase> {};

TEST_P(ReadEveryFormat, SameTopologyAsWritten) {
  const FormatCase& c = GetParam();
  test::TempDir dir;
  const TriMesh sphere = test::make_icosphere(2, 0.05);
  c.write(dir / c.file, sphere);
  const LoadedMesh loaded = read_mesh(dir / c.file);
  EXPECT_EQ(loaded.mesh.num_faces(), sphere.num_faces());
  EXPECT_EQ(loaded.mesh.num_vertices(), sphere.num_vertices());
  EXPECT_TRUE(loaded.report.closed);
  EXPECT_TRUE(loaded.report.consistently_oriented);
  EXPECT_EQ(loaded.report.genus, 0);
  EXPECT_EQ(loaded.units, Units::kMetres);
  EXPECT_NEAR(loaded.mesh.total_area(), sphere.total_area(), 1e-6 * sphere.total_area());
  EXPECT_EQ(loaded.sha256.size(), 64u);
  EXPECT_FALSE(loaded.reader.empty());
}

INSTANTIATE_TEST_SUITE_P(
    Formats, ReadEveryFormat,
    ::testing::Values(FormatCase{"stl_binary", "s.stl", [](auto& p, auto& m) { test::write_stl_binary(p, m); }},
                      FormatCase{"stl_binary_solid_header", "s.stl",
                                 [](auto& p, auto& m) { test::write_stl_binary(p, m, "solid but binary"); }},
                      FormatCase{"stl_ascii", "s.stl", [](auto& p, auto& m) { test::write_stl_ascii(p, m); }},
                      FormatCase{"ply_ascii", "s.ply", [](auto& p, auto& m) { test::write_ply_ascii(p, m); }},
                      FormatCase{"ply_binary", "s.ply", [](auto& p, auto& m) { test::write_ply_binary(p, m); }},
                      FormatCase{"obj", "s.obj", [](auto& p, auto& m) { test::write_obj(p, m); }},
                      FormatCase{"off", "s.off", [](auto& p, auto& m) { test::write_off(p, m); }}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ReadMesh, PlyKeepsUnreferencedVertices) {
  test::TempDir dir;
  Vertices v(4, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5, 0.5, 0.5;
  Faces f(1, 3);
  f << 0, 1, 2;
  test::write_ply_binary(dir / "t.ply", TriMesh(v, f));
  const LoadedMesh loaded = read_mesh(dir / "t.ply");
  EXPECT_EQ(loaded.report.num_vertices, 4);
  EXPECT_EQ(loaded.report.num_unreferenced_vertices, 1);
  const LoadedMesh repaired = read_mesh(dir / "t.ply", {.repair = true});
  EXPECT_EQ(repaired.mesh.num_vertices(), 3);
  ASSERT_EQ(repaired.repairs.size(), 1u);
  EXPECT_EQ(repaired.repairs[0].count, 1);
  // The report describes the file, not the repaired mesh.
  EXPECT_EQ(repaired.report.num_unreferenced_vertices, 1);
}

TEST(ReadMesh, StlWeldsMinusZeroWithPlusZero) {
  test::TempDir dir;
  Vertices v(4, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Faces f(4, 3);
  f << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  test::write_stl_binary(dir / "a.stl", TriMesh(v, f));
  // Rewrite one corner as -0.0 by hand: first corner x of face 0 at byte 84+12.
  std::string bytes = test::read_text(dir / "a.stl");
  const float negative_zero = -0.0f;
  std::memcpy(bytes.data() + 84 + 12, &negative_zero, 4);
  test::write_text(dir / "b.stl", bytes);
  const LoadedMesh loaded = read_mesh(dir / "b.stl");
  EXPECT_EQ(loaded.mesh.num_vertices(), 4);
  EXPECT_TRUE(loaded.report.closed);
}

TEST(ReadMesh, ObjPolygonsAreTriangulated) {
  test::TempDir dir;
  test::write_text(dir / "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n");
  const LoadedMesh loaded = read_mesh(dir / "quad.obj");
  EXPECT_EQ(loaded.mesh.num_faces(), 2);
  EXPECT_NEAR(loaded.mesh.total_area(), 1.0, 1e-12);
  ASSERT_EQ(loaded.notes.size(), 1u);
  EXPECT_NE(loaded.notes[0].find("triangulated 1 polygons"), std::string::npos);
}

TEST(ReadMesh, ThreeMfThroughAssimp) {
  test::TempDir dir;
  const TriMesh cube = test::make_cube(0.02);
  test::write_3mf(dir / "cube.3mf", cube);
  const LoadedMesh loaded = read_mesh(dir / "cube.3mf");
  EXPECT_EQ(loaded.format, MeshFormat::kThreeMf);
  EXPECT_EQ(loaded.mesh.num_faces(), 12);
  EXPECT_NEAR(loaded.mesh.total_area(), 6 * 0.02 * 0.02, 1e-9);
  EXPECT_NE(loaded.reader.find("Assimp"), std::string::npos);
}

TEST(ReadMesh, UnitsAutoGivenAndConverted) {
  test::TempDir dir;
  test::write_ply_binary(dir / "mm.ply", test::make_cube(40.0));  // a 40 mm cube
  const LoadedMesh autod = read_mesh(dir / "mm.ply");
  EXPECT_EQ(autod.units, Units::kMillimetres);
  EXPECT_DOUBLE_EQ(autod.scale_to_metres, 1e-3);
  EXPECT_NEAR(autod.mesh.diagonal(), 0.04 * std::sqrt(3.0), 1e-9);
  EXPECT_NE(autod.units_reason.find("millimetres"), std::string::npos);
  EXPECT_NEAR(autod.report.bbox_diagonal, autod.mesh.diagonal(), 1e-12);

  const LoadedMesh forced = read_mesh(dir / "mm.ply", {.units = Units::kMetres});
  EXPECT_EQ(forced.units, Units::kMetres);
  EXPECT_NEAR(forced.mesh.diagonal(), 40.0 * std::sqrt(3.0), 1e-9);

  test::write_ply_binary(dir / "m.ply", test::make_cube(0.1));
  EXPECT_EQ(read_mesh(dir / "m.ply").units, Units::kMetres);
  EXPECT_NEAR(read_mesh(dir / "m.ply", {.units = Units::kMillimetres}).mesh.diagonal(),
              read_mesh(dir / "m.ply").mesh.diagonal() * 1e-3, 1e-15);
}

// docs/io.md: a diagonal at or below the threshold is metres, above it
// millimetres. The boundary itself, in both directions.
TEST(ReadMesh, AutoUnitsThresholdIsInclusive) {
  test::TempDir dir;
  test::write_ply_binary(dir / "cube.ply", test::make_cube(1.5));
  const double diagonal = read_mesh(dir / "cube.ply", {.units = Units::kMetres}).report.bbox_diagonal;
  EXPECT_EQ(read_mesh(dir / "cube.ply", {.auto_mm_diagonal_threshold = diagonal}).units, Units::kMetres);
  EXPECT_EQ(read_mesh(dir / "cube.ply", {.auto_mm_diagonal_threshold = std::nextafter(diagonal, 0.0)}).units,
            Units::kMillimetres);
}

TEST(ReadMesh, ParseUnits) {
  EXPECT_EQ(parse_units("mm"), Units::kMillimetres);
  EXPECT_EQ(parse_units("m"), Units::kMetres);
  EXPECT_EQ(parse_units("auto"), Units::kAuto);
  EXPECT_EQ(parse_units("cm"), Units::kCentimetres);
  EXPECT_EQ(parse_units("in"), Units::kInches);
  EXPECT_THROW(parse_units("inch"), OptionError);
  EXPECT_THROW(parse_units("MM"), OptionError);
  for (const std::string& name : unit_names()) EXPECT_EQ(to_string(parse_units(name)), name);
}

// A 4-unit cube read as centimetres and as inches: 4 cm and 10.16 cm wide.
TEST(ReadMesh, CentimetresAndInchesScaleToMetres) {
  test::TempDir dir;
  test::write_ply_binary(dir / "cube.ply", test::make_cube(4.0));
  const LoadedMesh cm = read_mesh(dir / "cube.ply", {.units = Units::kCentimetres});
  EXPECT_EQ(cm.units, Units::kCentimetres);
  EXPECT_DOUBLE_EQ(cm.scale_to_metres, 0.01);
  EXPECT_NEAR(cm.mesh.total_area(), 6 * 0.04 * 0.04, 1e-12);
  EXPECT_EQ(cm.units_reason, "given (--units cm)");
  const LoadedMesh in = read_mesh(dir / "cube.ply", {.units = Units::kInches});
  EXPECT_DOUBLE_EQ(in.scale_to_metres, 0.0254);
  EXPECT_NEAR(in.mesh.diagonal(), 4 * 0.0254 * std::sqrt(3.0), 1e-12);
}

TEST(ReadMesh, Sha256OfKnownBytes) {
  test::TempDir dir;
  test::write_text(dir / "abc", "abc");
  EXPECT_EQ(sha256_file(dir / "abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

double enclosed_volume(const TriMesh& m) {
  double v = 0.0;
  for (std::int32_t f = 0; f < m.num_faces(); ++f) {
    v += m.vertex(m.faces()(f, 0)).dot(m.vertex(m.faces()(f, 1)).cross(m.vertex(m.faces()(f, 2)))) / 6.0;
  }
  return v;
}

TEST(ReadMesh, InwardNormalsOfAClosedPartAreTurnedOutAndSaid) {
  test::TempDir dir;
  const TriMesh cube = test::make_cube(0.02);
  ASSERT_GT(enclosed_volume(cube), 0.0);
  Faces inverted = cube.faces();
  inverted.col(1).swap(inverted.col(2));
  // Two parts: an inverted cube and, beside it, a correct one.
  const TriMesh right(cube.vertices().rowwise() + Eigen::RowVector3d(0.05, 0, 0), cube.faces());
  test::write_stl_binary(dir / "two.stl", test::concatenate(TriMesh(cube.vertices(), inverted), right));
  const LoadedMesh loaded = read_mesh(dir / "two.stl", {.units = Units::kMetres});
  EXPECT_NEAR(enclosed_volume(loaded.mesh), 2 * 0.02 * 0.02 * 0.02, 1e-10);  // STL stores floats
  ASSERT_FALSE(loaded.notes.empty());
  EXPECT_NE(loaded.notes.back().find("reversed the winding of 12 faces"), std::string::npos) << loaded.notes.back();
  EXPECT_EQ(loaded.mesh.num_faces(), 24);
  // An open surface keeps its winding, whichever way it faces.
  Faces down = test::make_grid(4, 0.01).faces();
  down.col(1).swap(down.col(2));
  test::write_stl_binary(dir / "open.stl", TriMesh(test::make_grid(4, 0.01).vertices(), down));
  const LoadedMesh open = read_mesh(dir / "open.stl", {.units = Units::kMetres});
  EXPECT_LT(open.mesh.normal(0).z(), 0.0);
}

}  // namespace
}  // namespace coverpath
