// The fuzzers' seed corpora (fuzz/corpus/NAME/seed-*) are written by this
// test code, so every seed is an input the readers accept: the fuzzer starts
// from files that reach deep into each parser, not from noise.
//
//   COVERPATH_FUZZ_SEEDS_OUT=fuzz/corpus build/tests/coverpath_tests --gtest_filter='FuzzSeeds.*'
//
// (`make fuzz-seeds`) writes them there. Without it, the test writes them to
// a scratch folder, checks that each one reads as intended, and that the
// stored corpus holds every seed, so a new seed cannot be forgotten.

#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/robot/cell.h"
#include "coverpath/segment/ccvt.h"
#include "coverpath/segment/segmentation_io.h"
#include "coverpath/tour/coverage_tour.h"
#include "support/fixtures.h"

#include "../../fuzz/fuzz_meshes.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <map>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

struct MeshSeed {
  std::string name;  // file name under corpus/FORMAT/
  std::function<void(const fs::path&)> write;
  std::int32_t faces;  // what read_mesh must return
};

TriMesh defect_sphere() {
  return test::inject_defects(test::make_icosphere(1, 0.02), {.duplicates = 0.1, .fins = 0.05, .slivers = 0.05}).mesh;
}

// Per mesh harness, its seeds.
std::map<std::string, std::vector<MeshSeed>> mesh_seeds() {
  const TriMesh cube = test::make_cube(0.02);
  const TriMesh sphere = test::make_icosphere(1, 0.02);
  const TriMesh defects = defect_sphere();
  const TriMesh two = test::concatenate(cube, test::make_grid(2, 0.01));
  using test::write_3mf, test::write_obj, test::write_off, test::write_ply_ascii, test::write_ply_binary,
      test::write_stl_ascii, test::write_stl_binary, test::write_text;
  auto with = [](auto writer, TriMesh mesh) { return [writer, mesh](const fs::path& p) { writer(p, mesh); }; };
  return {
      {"stl",
       {{"seed-cube-binary.stl", [cube](const fs::path& p) { write_stl_binary(p, cube); }, 12},
        {"seed-cube-ascii.stl", with(write_stl_ascii, cube), 12},
        {"seed-defects-binary.stl", [defects](const fs::path& p) { write_stl_binary(p, defects); },
         defects.num_faces()},
        {"seed-two-parts-ascii.stl", with(write_stl_ascii, two), two.num_faces()}}},
      {"ply",
       {{"seed-cube-ascii.ply", with(write_ply_ascii, cube), 12},
        {"seed-cube-binary.ply", with(write_ply_binary, cube), 12},
        {"seed-defects-binary.ply", with(write_ply_binary, defects), defects.num_faces()},
        {"seed-sphere-ascii.ply", with(write_ply_ascii, sphere), sphere.num_faces()},
        // A quad and a pentagon with colours and a comment: fan-triangulated.
        {"seed-polygons.ply",
         [](const fs::path& p) {
           write_text(p,
                      "ply\nformat ascii 1.0\ncomment polygons\nelement vertex 5\nproperty float x\n"
                      "property float y\nproperty float z\nproperty uchar red\nelement face 2\n"
                      "property list uchar int vertex_indices\nend_header\n0 0 0 1\n1 0 0 2\n1 1 0 3\n"
                      "0 1 0 4\n0.5 1.5 0 5\n4 0 1 2 3\n5 0 1 2 4 3\n");
         },
         5}}},
      {"obj",
       {{"seed-cube.obj", with(write_obj, cube), 12},
        {"seed-defects.obj", with(write_obj, defects), defects.num_faces()},
        // Normals, texture coordinates, a group, a quad and negative indices.
        {"seed-polygons.obj",
         [](const fs::path& p) {
           write_text(p,
                      "# quad\no part\ng side\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
                      "vn 0 0 1\nusemtl none\nf 1/1/1 2/2/1 3/3/1 4//1\nf -4 -2 -1\n");
         },
         3}}},
      {"off",
       {{"seed-cube.off", with(write_off, cube), 12},
        {"seed-sphere.off", with(write_off, sphere), sphere.num_faces()},
        {"seed-quad.off",
         [](const fs::path& p) { write_text(p, "OFF\n# a quad\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"); },
         2}}},
      {"3mf",
       {{"seed-cube.3mf", with(write_3mf, cube), 12}, {"seed-sphere.3mf", with(write_3mf, sphere), sphere.num_faces()}}},
  };
}

// Cell files: the examples, and each kind of obstacle and setup.
std::map<std::string, std::string> cell_seeds() {
  const fs::path examples = fs::path(COVERPATH_SOURCE_DIR) / "examples";
  return {
      {"seed-example-cell.yaml", test::read_text(examples / "cell.yaml")},
      {"seed-example-setups.yaml", test::read_text(examples / "cell_setups.yaml")},
      {"seed-obstacles.yaml",
       "robot: ur5e\nbase: {xyz: [0.1, 0, 0], rpy: [0, 0, 0.5]}\nobstacles:\n"
       "  - {name: table, box: [1.2, 1.2, 0.05], xyz: [0, 0, -0.025]}\n"
       "  - {name: post, cylinder: {radius: 0.05, length: 0.3}, xyz: [0.3, -0.3, 0.15], rpy: [0, 0.1, 0]}\n"
       "tool: {length: 0.12, radius: 0.008}\ndwell_s: 0\nspeed_scale: 0.5\nblend_rad: 0.02\n"},
      {"seed-setups-list.yaml",
       "part: {position: [0.3, 0.1, 0.05], rpy: [1.5707963267948966, 0, 0], holder: false}\n"
       "setups:\n  - {rpy: [0, 0, 0]}\n  - {rpy: [3.141592653589793, 0, 0], offset: [0, 0, 0.01], name: upside down}\n"
       "free_roll: false\nrotation_steps: 6\norder_by_joint_time: false\n"},
      {"seed-auto.yaml",
       "robot: ur10e\npart: {position: auto, holder_size: [0.05, 0.03]}\nsetups: auto\n"
       "setup_search: {resting_poses: 4, turns: 2, max_setups: 2}\n"
       "placement: {radius: [0.3, 0.6], azimuth: [-1, 1], radii: 3, azimuths: 5, refine_evaluations: 8}\n"
       "home: [0, -1.5, 1.5, -1.5, -1.5, 0]\ntheta_r: 0.9\nplanner_checks: 5000\ninsertion_searches: 0\nseed: 7\n"},
  };
}

std::map<std::string, std::string> start_seeds() {
  return {{"seed-cluster", "12"}, {"seed-zero", "0"}, {"seed-point", "0.01,0.02,0.1"}, {"seed-exponent", "-5e-1,1e-3,2E0"}};
}

// Writes every seed under `root`/NAME/, checking each as it goes.
std::vector<fs::path> write_and_check_seeds(const fs::path& root) {
  std::vector<fs::path> written;
  for (const auto& [format, seeds] : mesh_seeds()) {
    fs::create_directories(root / format);
    for (const MeshSeed& seed : seeds) {
      const fs::path path = root / format / seed.name;
      seed.write(path);
      const LoadedMesh loaded = read_mesh(path, {.units = Units::kMetres});
      EXPECT_EQ(loaded.mesh.num_faces(), seed.faces) << path;
      written.push_back(path);
    }
  }
  fs::create_directories(root / "cell");
  for (const auto& [name, text] : cell_seeds()) {
    const fs::path path = root / "cell" / name;
    test::write_text(path, text);
    EXPECT_NO_THROW(read_cell_file(path)) << path;
    written.push_back(path);
  }
  fs::create_directories(root / "segmentation");
  const TriMesh grid = fuzz::segmentation_mesh();
  for (const std::int32_t m : {1, 3, 7}) {
    const Segmentation seg = segment_ccvt(grid, {.num_clusters = m});
    const fs::path path = root / "segmentation" / ("seed-" + std::to_string(m) + "-clusters.json");
    test::write_text(path, segmentation_to_json(seg, {.num_clusters = m}).dump(1));
    EXPECT_EQ(segmentation_from_json(path, grid).face_cluster, seg.face_cluster) << path;
    written.push_back(path);
  }
  fs::create_directories(root / "start");
  for (const auto& [name, text] : start_seeds()) {
    const fs::path path = root / "start" / name;
    test::write_text(path, text);
    EXPECT_NO_THROW(parse_tour_start(text)) << text;
    written.push_back(path);
  }
  return written;
}

TEST(FuzzSeeds, EverySeedReadsAndIsInTheStoredCorpus) {
  if (const char* out = std::getenv("COVERPATH_FUZZ_SEEDS_OUT")) {
    const std::vector<fs::path> written = write_and_check_seeds(out);
    std::printf("wrote %zu seeds under %s\n", written.size(), out);
    return;
  }
  test::TempDir scratch;
  const fs::path stored = fs::path(COVERPATH_SOURCE_DIR) / "fuzz" / "corpus";
  for (const fs::path& seed : write_and_check_seeds(scratch.path())) {
    const fs::path relative = fs::relative(seed, scratch.path());
    EXPECT_TRUE(fs::is_regular_file(stored / relative))
        << relative << " is missing from fuzz/corpus: run `make fuzz-seeds` and commit it";
  }
}

TEST(FuzzSeeds, StartTextsAreParsedOrRefused) {
  EXPECT_EQ(parse_tour_start("12").cluster, 12);
  const TourStart point = parse_tour_start("0.01,0.02,0.1");
  ASSERT_TRUE(point.point.has_value());
  EXPECT_DOUBLE_EQ(point.point->z(), 0.1);
  EXPECT_EQ(point.cluster, -1);
  for (const char* bad : {"", "-1", "12x", "1,2", "1,2,3,4", "nan,0,0", "inf,0,0", "0,1e999,0", "1,,2", "x,y,z"}) {
    EXPECT_THROW(parse_tour_start(bad), OptionError) << "'" << bad << "'";
  }
}

}  // namespace
}  // namespace coverpath
