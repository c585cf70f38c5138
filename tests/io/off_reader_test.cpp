// coverpath's own ASCII OFF reader against CGAL's read_OFF, its oracle: on
// every sound file both must give the same points, bit for bit, and the same
// polygons. The files are generated with every liberty the format allows
// (colours, normals, homogeneous and texture coordinates, comments, blank
// lines, CRLF, tabs, polygons, counts sharing a line).

#include "io/detail/polygon_soup.h"

#include "coverpath/core/exceptions.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <sstream>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

detail::PolygonSoup ours(const fs::path& path) {
  detail::PolygonSoup soup;
  detail::read_off(path, fs::file_size(path), soup);
  return soup;
}

detail::PolygonSoup oracle(const fs::path& path) {
  detail::PolygonSoup soup;
  EXPECT_TRUE(detail::read_off_cgal(path, soup)) << path;
  return soup;
}

void expect_same(const fs::path& path) {
  const detail::PolygonSoup a = ours(path);
  const detail::PolygonSoup b = oracle(path);
  ASSERT_EQ(a.points.size(), b.points.size()) << path;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    ASSERT_EQ(a.points[i], b.points[i]) << path << " vertex " << i;
  }
  ASSERT_EQ(a.polygons, b.polygons) << path;
}

TEST(OffReader, AgreesWithCgalOnHandWrittenFiles) {
  test::TempDir dir;
  const std::map<std::string, std::string> files = {
      {"plain", "OFF\n4 2 5\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n"},
      {"counts-on-magic-line", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
      {"comments", "# made by hand\nOFF # magic\n\n# counts next\n3 1 0\n0 0 0 # a\n#\n1 0 0\n\n0 1 0\n3 0 1 2 # face\n"},
      {"crlf-tabs", "OFF\r\n3\t1\t0\r\n0\t0\t0\r\n1 0 0\r\n0\t1 0\r\n3 0\t1 2\r\n"},
      {"quad-and-pentagon", "OFF\n6 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 2 0\n-1 1 0\n4 0 1 2 3\n4 3 2 4 5\n"},
      {"face-colours", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 255 0 0\n3 0 2 1 0.5 0.5 0.5 1\n"},
      {"coff", "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n"},
      {"noff", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n"},
      {"cnoff", "CNOFF\n3 1 0\n0 0 0 0 0 1 1 0 0 1\n1 0 0 0 0 1 0 1 0 1\n0 1 0 0 0 1 0 0 1 1\n3 0 1 2\n"},
      {"noff-dimension", "nOFF\n3\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
      {"numbers", "OFF\n3 1 0\n1e-3 -2.5E+2 +0.125\n.5 -0. 3.\n1.7976931348623157e308 4.9e-324 0.1\n3 0 1 2\n"},
      {"no-trailing-newline", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2"},
  };
  for (const auto& [name, text] : files) {
    const fs::path path = dir / (name + ".off");
    test::write_text(path, text);
    expect_same(path);
  }
}

// Random meshes written with random liberties, read by both.
TEST(OffReader, AgreesWithCgalOnRandomFiles) {
  test::TempDir dir;
  std::mt19937 rng(20261218);
  std::uniform_real_distribution<double> coordinate(-1e3, 1e3);
  std::uniform_int_distribution<int> coin(0, 3);
  for (int file = 0; file < 60; ++file) {
    const int num_vertices = 3 + static_cast<int>(rng() % 200);
    const int num_faces = 1 + static_cast<int>(rng() % 300);
    const bool colour = coin(rng) == 0;
    const bool normal = coin(rng) == 0;
    // Every face coloured or none: CGAL, the oracle, takes the first face's
    // colour count for all and reads past the line of an uncoloured one
    // (ASan); coverpath's reader takes each face as it comes (MixedFaceColours).
    const bool face_colour = coin(rng) == 0;
    std::ostringstream out;
    out.precision(1 + static_cast<int>(rng() % 17));
    if (coin(rng) == 0) out << "# random file " << file << "\n";
    out << (colour ? "C" : "") << (normal ? "N" : "") << "OFF" << (coin(rng) == 0 ? " " : "\n");
    out << num_vertices << ' ' << num_faces << ' ' << 0 << "\n";
    auto gap = [&] { return coin(rng) == 0 ? "\t" : coin(rng) == 0 ? "  " : " "; };
    auto end = [&] { return coin(rng) == 0 ? " # note\n" : coin(rng) == 0 ? "\n\n" : coin(rng) == 0 ? "\r\n" : "\n"; };
    for (int v = 0; v < num_vertices; ++v) {
      out << coordinate(rng) << gap() << coordinate(rng) << gap() << coordinate(rng);
      if (normal) out << " 0 0 1";
      if (colour) out << " 0.25 0.5 0.75 1";
      out << end();
    }
    for (int f = 0; f < num_faces; ++f) {
      const int corners = std::min(3 + static_cast<int>(rng() % 4), num_vertices);
      out << corners;
      for (int k = 0; k < corners; ++k) out << gap() << rng() % static_cast<unsigned>(num_vertices);
      if (face_colour) out << " 200 100 50";
      out << end();
    }
    const fs::path path = dir / ("random-" + std::to_string(file) + ".off");
    test::write_text(path, out.str());
    expect_same(path);
  }
}

TEST(OffReader, MixedFaceColoursRead) {
  test::TempDir dir;
  const fs::path path = dir / "mixed.off";
  test::write_text(path, "COFF\n5 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 2 0\n4 0 1 3 2 200 100 50\n3 1 4 3\n");
  const detail::PolygonSoup soup = ours(path);
  ASSERT_EQ(soup.polygons.size(), 2u);
  EXPECT_EQ(soup.polygons[0], (std::vector<std::int64_t>{0, 1, 3, 2}));
  EXPECT_EQ(soup.polygons[1], (std::vector<std::int64_t>{1, 4, 3}));
}

TEST(OffReader, RefusalsNameTheLine) {
  test::TempDir dir;
  const std::string head = "OFF\n3 1 0\n0 0 0\n1 0 0\n";
  const std::map<std::string, std::pair<std::string, std::string>> cases = {
      {"word", {head + "0 one 0\n3 0 1 2\n", "line 5: OFF vertex 2 has 'one' where a number belongs"}},
      {"nan", {head + "0 nan 0\n3 0 1 2\n", "line 5: OFF vertex 2 has the coordinate 'nan', not a finite number"}},
      {"fraction-index", {head + "0 1 0\n3 0 1 1.5\n", "line 6: OFF face 0 names vertex 1.5"}},
      {"fraction-count", {head + "0 1 0\n3.0 0 1 2\n", "line 6: OFF face 0 starts with '3.0'"}},
      {"cut", {head + "# the third vertex is lost\n", "ends after 2 of its 3 vertices: it is cut short"}},
      {"no-faces-line", {head + "0 1 0\n", "ends after 0 of its 1 faces"}},
      {"magic", {"PLY\n3 1 0\n", "does not start with 'OFF'"}},
      {"header", {"OFF\n3\n", "ends in its header, before the face count"}},
      {"at-infinity", {"4OFF\n3 1 0\n0 0 0 1\n1 0 0 0\n0 1 0 1\n3 0 1 2\n", "line 4: OFF vertex 1 has the homogeneous coordinate 0"}},
      {"zero-byte", {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n" + std::string(1, '\0'), "contains binary data"}},
  };
  for (const auto& [name, c] : cases) {
    const fs::path path = dir / (name + ".off");
    test::write_text(path, c.first);
    try {
      ours(path);
      ADD_FAILURE() << name << ": read; wanted '" << c.second << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.second), std::string::npos) << name << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
}

TEST(OffReader, HomogeneousCoordinatesAreDivided) {
  test::TempDir dir;
  const fs::path path = dir / "4off.off";
  test::write_text(path, "4OFF\n3 1 0\n0 0 0 2\n2 0 0 2\n0 3 0 0.5\n3 0 1 2\n");
  const detail::PolygonSoup soup = ours(path);
  ASSERT_EQ(soup.points.size(), 3u);
  EXPECT_EQ(soup.points[1], (std::array<double, 3>{1.0, 0.0, 0.0}));
  EXPECT_EQ(soup.points[2], (std::array<double, 3>{0.0, 6.0, 0.0}));
}

}  // namespace
}  // namespace coverpath
