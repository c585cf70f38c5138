// Reads every mesh of the shared catalogue (COVERPATH_TEST_MESHES) and checks
// the report against the facts ../shared/meshes/SOURCES.md lists for it.
#include "coverpath/io/read_mesh.h"

#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

struct Facts {
  std::int64_t faces = -1, vertices = -1, components = -1, boundary_loops = -1;
  bool watertight = false;
  Eigen::Vector3d bbox_size = Eigen::Vector3d::Zero();
  std::string units;
  std::string topology;  // free text of the details table
};

std::int64_t to_int(std::string s) {
  s.erase(std::remove(s.begin(), s.end(), ','), s.end());
  return std::stoll(s);
}

std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string cell;
  std::getline(s, cell, '|');
  while (std::getline(s, cell, '|')) {
    const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
    out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  return out;
}

std::map<std::string, Facts> read_sources(const fs::path& file) {
  std::map<std::string, Facts> facts;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    const auto c = cells(line);
    if (c.size() < 5 || c[0].size() < 3 || c[0].front() != '`' || c[0].back() != '`') continue;
    Facts& f = facts[c[0].substr(1, c[0].size() - 2)];
    if (c.size() == 9 && (c[3] == "yes" || c[3] == "NO")) {  // summary table
      f.faces = to_int(c[1]);
      f.vertices = to_int(c[2]);
      f.watertight = c[3] == "yes";
      f.components = to_int(c[4]);
      f.boundary_loops = to_int(c[5]);
      std::string dims = c[6];
      for (std::size_t x = dims.find(" x "); x != std::string::npos; x = dims.find(" x ")) dims.replace(x, 3, " ");
      std::stringstream size(dims);
      size >> f.bbox_size.x() >> f.bbox_size.y() >> f.bbox_size.z();
      f.units = c[7];
    } else if (c.size() >= 10) {  // details table
      f.topology = c[3];
    }
  }
  return facts;
}

// "N <phrase>" in the topology text (N may hold thousands commas), if present.
std::optional<std::int64_t> count_of(const std::string& text, const std::string& phrase) {
  for (std::size_t at = text.find(" " + phrase); at != std::string::npos; at = text.find(" " + phrase, at + 1)) {
    std::size_t begin = at;
    while (begin > 0 && (std::isdigit(static_cast<unsigned char>(text[begin - 1])) || text[begin - 1] == ',')) --begin;
    if (begin < at && std::isdigit(static_cast<unsigned char>(text[begin]))) return to_int(text.substr(begin, at - begin));
  }
  return std::nullopt;
}

TEST(Catalogue, EveryMeshMatchesItsListedFacts) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  ASSERT_TRUE(fs::exists(dir / "SOURCES.md")) << dir << " has no SOURCES.md";
  const auto facts = read_sources(dir / "SOURCES.md");
  int checked = 0;
  for (const fs::path& path : test::catalogue_meshes(dir)) {
    const std::string name = path.filename().string();
    SCOPED_TRACE(name);
    LoadedMesh loaded;
    ASSERT_NO_THROW(loaded = read_mesh(path)) << "catalogue meshes are all readable";
    const MeshReport& r = loaded.report;
    const auto it = facts.find(name);
    ASSERT_NE(it, facts.end()) << "not listed in SOURCES.md";
    const Facts& f = it->second;
    ++checked;
    EXPECT_EQ(r.num_faces, f.faces);
    EXPECT_EQ(r.num_vertices, f.vertices);
    EXPECT_EQ(r.num_components, f.components);
    EXPECT_EQ(r.num_boundary_loops, f.boundary_loops);
    const bool watertight = r.closed && r.manifold && r.consistently_oriented && r.num_repeated_index_faces == 0;
    EXPECT_EQ(watertight, f.watertight);
    // Sizes are listed to 4 significant digits in file units.
    const Eigen::Vector3d size = (r.bbox_max - r.bbox_min) / loaded.scale_to_metres;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(size[k], f.bbox_size[k], 6e-4 * f.bbox_size.maxCoeff() + 1e-12);
    if (f.units.rfind("millimetres", 0) == 0) {
      EXPECT_EQ(loaded.units, Units::kMillimetres);
    }
    if (f.units.find("metres") != std::string::npos && f.units.find("milli") == std::string::npos) {
      EXPECT_EQ(loaded.units, Units::kMetres);
    }

    const std::string& t = f.topology;
    EXPECT_EQ(r.num_boundary_edges, count_of(t, "boundary edges").value_or(0));
    EXPECT_EQ(r.num_unreferenced_vertices, count_of(t, "unreferenced vertices").value_or(0));
    EXPECT_EQ(r.num_nonmanifold_edges, count_of(t, "non-manifold edges").value_or(0));
    EXPECT_EQ(r.num_nonmanifold_vertices, count_of(t, "non-manifold vertices").value_or(0));
    EXPECT_EQ(r.num_duplicate_faces, count_of(t, "duplicate faces").value_or(0));
    EXPECT_EQ(r.num_degenerate_faces, count_of(t, "zero-area faces").value_or(0));
    EXPECT_EQ(r.num_inconsistent_edges, count_of(t, "inconsistently-oriented edges").value_or(0));
    if (auto largest = count_of(t, "faces)")) {
      EXPECT_EQ(r.largest_component_faces, *largest);
    }
    if (const auto g = t.find("genus "); g != std::string::npos) {
      ASSERT_TRUE(r.genus.has_value());
      EXPECT_EQ(*r.genus, std::stoll(t.substr(g + 6)));
    }
  }
  EXPECT_GE(checked, 40);
}

TEST(Catalogue, FactsTheIssueNames) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  const LoadedMesh bunny = read_mesh(dir / "bun_zipper.ply");
  EXPECT_EQ(bunny.report.num_faces, 69451);
  EXPECT_EQ(bunny.report.num_vertices, 35947);
  EXPECT_EQ(bunny.report.num_unreferenced_vertices, 1113);
  EXPECT_EQ(bunny.report.num_boundary_loops, 5);
  EXPECT_EQ(bunny.units, Units::kMetres);
  EXPECT_EQ(read_mesh(dir / "tiny_blobby_3cc.ply").report.num_components, 3);
  EXPECT_FALSE(read_mesh(dir / "tiny_open_cube.ply").report.closed);
  EXPECT_FALSE(read_mesh(dir / "tiny_cube_shuffled.ply").report.consistently_oriented);
  // The STL copy of the bunny welds to the referenced vertices of the PLY.
  const LoadedMesh stl = read_mesh(dir / "bunny_binary.stl");
  EXPECT_EQ(stl.report.num_vertices, 35947 - 1113);
  EXPECT_NEAR(stl.mesh.total_area(), bunny.mesh.total_area(), 1e-9);
  // A binary STL whose header starts with "solid".
  EXPECT_EQ(read_mesh(dir / "tiny_binary_stl_header_solid.stl").report.num_faces, 12);
  // Repair on the bunny drops exactly the unreferenced vertices.
  const LoadedMesh repaired = read_mesh(dir / "bun_zipper.ply", {.repair = true});
  EXPECT_EQ(repaired.mesh.num_vertices(), 35947 - 1113);
  EXPECT_EQ(repaired.mesh.num_faces(), 69451);
  // Prusa parts are millimetres and come out in metres.
  const LoadedMesh shroud = read_mesh(dir / "prusa_fan_shroud.stl");
  EXPECT_EQ(shroud.units, Units::kMillimetres);
  EXPECT_NEAR(shroud.report.bbox_max.x() - shroud.report.bbox_min.x(), 0.0433, 1e-4);
}

}  // namespace
}  // namespace coverpath
