// The command-line tool as a user meets it: exit codes, messages, outputs.
#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

using test::CliRun;

CliRun run(const std::string& args, const test::TempDir& dir, const std::string& prefix = "") {
  return test::run_cli(args, dir, prefix);
}

// As `run`, but as user nobody when the suite runs as root, where file
// permissions stop nothing (util-linux's setpriv drops the rights).
CliRun run_as_nobody(const std::string& args, const test::TempDir& dir) {
  return run(args, dir, "setpriv --reuid=65534 --regid=65534 --clear-groups ");
}

// The keys docs/artifacts.md lists for one report.json section: the
// backquoted names in the first column of the table under "### `name`".
std::set<std::string> documented_keys(const std::string& section) {
  std::istringstream doc(test::read_text(fs::path(COVERPATH_SOURCE_DIR) / "docs" / "artifacts.md"));
  std::set<std::string> keys;
  bool inside = false;
  for (std::string line; std::getline(doc, line);) {
    if (line.rfind("#", 0) == 0) {
      inside = line == "### `" + section + "`";
      continue;
    }
    if (!inside || line.rfind("| `", 0) != 0) continue;
    const std::string first = line.substr(1, line.find('|', 1) - 1);
    for (std::size_t at = first.find('`'); at != std::string::npos; at = first.find('`', at + 1)) {
      const std::size_t end = first.find('`', at + 1);
      keys.insert(first.substr(at + 1, end - at - 1));
      at = end;
    }
  }
  return keys;
}

std::set<std::string> keys_of(const nlohmann::json& object) {
  std::set<std::string> keys;
  for (const auto& [key, value] : object.items()) keys.insert(key);
  return keys;
}

class Cli : public ::testing::Test {
 protected:
  test::TempDir dir;
};

TEST_F(Cli, VersionAndHelp) {
  const CliRun v = run("--version", dir);
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find("coverpath 0."), std::string::npos) << v.out;
  const CliRun h = run("--help", dir);
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("info"), std::string::npos);
  EXPECT_NE(h.out.find("plan"), std::string::npos);
  const CliRun bad = run("frobnicate", dir);
  EXPECT_EQ(bad.code, exit_code(ErrorKind::kUsage));
}

TEST_F(Cli, InfoJsonIsCorrect) {
  test::write_ply_binary(dir / "cube.ply", test::make_cube(30.0));
  const CliRun r = run("info --json " + (dir / "cube.ply").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["mesh"]["faces"], 12);
  EXPECT_EQ(j["mesh"]["closed"], true);
  EXPECT_EQ(j["mesh"]["genus"], 0);
  EXPECT_EQ(j["input"]["units"], "mm");
  EXPECT_NEAR(j["mesh"]["bbox_diagonal_m"].get<double>(), 0.03 * std::sqrt(3.0), 1e-9);
  const CliRun human = run("info --units m " + (dir / "cube.ply").string(), dir);
  EXPECT_EQ(human.code, 0);
  EXPECT_NE(human.out.find("given (--units m)"), std::string::npos) << human.out;
}

TEST_F(Cli, BadInputsGetDistinctCodesAndNoOutput) {
  test::write_text(dir / "empty.stl", "");
  test::write_text(dir / "notes.txt", "hello");
  fs::create_directory(dir / "adir");
  const std::pair<std::string, ErrorKind> cases[] = {
      {(dir / "missing.ply").string(), ErrorKind::kFileNotFound},
      {(dir / "adir").string(), ErrorKind::kNotAFile},
      {(dir / "empty.stl").string(), ErrorKind::kEmptyMesh},
      {(dir / "notes.txt").string(), ErrorKind::kUnsupportedFormat},
  };
  for (const auto& [path, kind] : cases) {
    const CliRun r = run("plan " + path + " -o " + (dir / "out").string(), dir);
    EXPECT_EQ(r.code, exit_code(kind)) << r.err;
    EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    // The output folder was prepared but holds nothing: no half-written artifact.
    EXPECT_TRUE(!fs::exists(dir / "out") || fs::is_empty(dir / "out"));
  }
  const CliRun units = run("info --units furlong " + (dir / "empty.stl").string(), dir);
  EXPECT_EQ(units.code, exit_code(ErrorKind::kUsage));
}

// docs/cli.md's exit codes, as the numbers a script would test for: each one
// the tool really returns for the case the table names. The table in the doc
// and the error kinds' names must say the same.
TEST_F(Cli, ExitCodesAreTheDocumentedNumbers) {
  std::map<std::string, int> documented;
  {
    std::istringstream doc(test::read_text(fs::path(COVERPATH_SOURCE_DIR) / "docs" / "cli.md"));
    // Rows "| 12 | `file_unreadable` | ...": a number, then a name in backticks.
    for (std::string line; std::getline(doc, line);) {
      std::istringstream cells(line);
      std::string bar, number, name;
      if (!(cells >> bar >> number >> bar >> name) || line[0] != '|' || bar != "|") continue;
      if (number.find_first_not_of("0123456789") != std::string::npos) continue;
      if (name.size() < 3 || name.front() != '`' || name.back() != '`') continue;
      documented[name.substr(1, name.size() - 2)] = std::stoi(number);
    }
  }
  const std::map<std::string, int> expected{
      {"internal", 1},         {"usage", 2},           {"file_not_found", 10}, {"not_a_file", 11},
      {"file_unreadable", 12}, {"unsupported_format", 13}, {"malformed_file", 14}, {"size_limit", 15},
      {"invalid_mesh", 16},    {"empty_mesh", 17},     {"output_exists", 20},  {"output_failed", 21},
      {"invalid_option", 22},  {"bad_cell", 23},          {"refused", 24},        {"bad_manifest", 25},
      {"parts_not_planned", 26}};
  EXPECT_EQ(documented, expected) << "docs/cli.md's exit-code table changed: scripts depend on these numbers";
  for (const ErrorKind kind :
       {ErrorKind::kInternal, ErrorKind::kUsage, ErrorKind::kFileNotFound, ErrorKind::kNotAFile,
        ErrorKind::kFileUnreadable, ErrorKind::kUnsupportedFormat, ErrorKind::kMalformedFile, ErrorKind::kSizeLimit,
        ErrorKind::kInvalidMesh, ErrorKind::kEmptyMesh, ErrorKind::kOutputExists, ErrorKind::kOutputFailed,
        ErrorKind::kInvalidOption, ErrorKind::kBadCell, ErrorKind::kRefused, ErrorKind::kBadManifest,
        ErrorKind::kPartsNotPlanned}) {
    ASSERT_TRUE(expected.count(to_string(kind))) << to_string(kind);
    EXPECT_EQ(exit_code(kind), expected.at(to_string(kind))) << to_string(kind);
  }

  // Each case as a user meets it.
  test::write_stl_binary(dir / "part.stl", test::make_icosphere(2, 20.0));
  test::write_text(dir / "empty.stl", "");
  test::write_text(dir / "notes.txt", "hello");
  test::write_text(dir / "cut.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n");
  test::write_text(dir / "huge.off", "OFF\n100000000000 1 0\n0 0 0\n");
  test::write_text(dir / "index.ply",
                   "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  test::write_text(dir / "cell.yaml", "tool: {lenght: 0.2}\n");
  test::write_text(dir / "a-file", "x");
  fs::create_directory(dir / "adir");
  fs::create_directory(dir / "full");
  test::write_text(dir / "full" / "x", "x");
  const std::string part = (dir / "part.stl").string(), out = " -o " + (dir / "out").string();
  const std::pair<std::string, int> cases[] = {
      {"--version", 0},
      {"frobnicate", 2},
      {"plan " + part, 2},  // no -o
      {"plan " + (dir / "missing.ply").string() + out, 10},
      {"plan " + (dir / "adir").string() + out, 11},
      {"plan " + (dir / "notes.txt").string() + out, 13},
      {"plan " + (dir / "cut.stl").string() + out, 14},
      {"plan " + (dir / "huge.off").string() + out, 15},
      {"plan " + (dir / "index.ply").string() + out, 16},
      {"plan " + (dir / "empty.stl").string() + out, 17},
      {"plan " + part + " -o " + (dir / "full").string(), 20},
      {"plan " + part + " -o " + (dir / "a-file").string(), 21},
      {"plan --start 1 " + part + out, 22},
      {"robot --cell " + (dir / "cell.yaml").string() + " " + part + out, 23},
  };
  for (const auto& [args, code] : cases) {
    const CliRun r = run(args, dir);
    EXPECT_EQ(r.code, code) << "coverpath " << args << "\n" << r.err;
  }
  // 12: permissions stop reads only for a user without root's override.
  fs::permissions(dir.path(), fs::perms::owner_all | fs::perms::group_exec | fs::perms::others_exec);
  test::write_stl_binary(dir / "locked.stl", test::make_cube());
  fs::permissions(dir / "locked.stl", fs::perms::none);
  const CliRun locked =
      ::geteuid() == 0 ? run_as_nobody("info " + (dir / "locked.stl").string(), dir) : run("info " + (dir / "locked.stl").string(), dir);
  EXPECT_EQ(locked.code, 12) << locked.err;
  EXPECT_NE(locked.err.find("locked.stl"), std::string::npos) << locked.err;
}

TEST_F(Cli, PlanWritesReportAndRefusesNonEmptyOut) {
  test::write_stl_binary(dir / "part.stl", test::make_icosphere(2, 20.0));
  const std::string out = (dir / "out").string();
  const CliRun first = run("plan " + (dir / "part.stl").string() + " -o " + out, dir);
  ASSERT_EQ(first.code, 0) << first.err;
  const auto report = nlohmann::json::parse(test::read_text(dir / "out" / "report.json"));
  EXPECT_EQ(report["tool"], "coverpath");
  EXPECT_EQ(report["input"]["units"], "mm");
  EXPECT_EQ(report["input"]["sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(report["mesh"]["faces"], 320);
  EXPECT_TRUE(report["timings_s"].contains("read_mesh"));
  const auto& metrics = report["metrics"];
  EXPECT_GT(metrics["coverage_pct"].get<double>(), 50.0);
  EXPECT_LE(metrics["coverage_pct"].get<double>(), 100.0);
  EXPECT_LE(metrics["overlap_pct"].get<double>(), metrics["coverage_pct"].get<double>());
  EXPECT_EQ(metrics["viewpoints"], report["segment"]["num_clusters"]);
  // Every stage ran: report.json has exactly the keys docs/artifacts.md lists.
  EXPECT_EQ(keys_of(metrics), documented_keys("metrics"));
  std::set<std::string> robot_keys = documented_keys("robot");
  robot_keys.erase("total");  // the timings table's row that follows
  // The several-setups keys (documented in the table after) are absent from a one-setup plan.
  EXPECT_EQ(robot_keys.erase("setups") + robot_keys.erase("setup_choice"), 2u);
  EXPECT_EQ(keys_of(report["robot"]), robot_keys);
  for (const char* file : {"trajectory.json", "trajectory.csv", "toolpath.yaml"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / file)) << file;
  }
  const auto trajectory = nlohmann::json::parse(test::read_text(dir / "out" / "trajectory.json"));
  EXPECT_EQ(trajectory["joint_names"].size(), 6u);
  ASSERT_GE(trajectory["points"].size(), 2u);
  EXPECT_EQ(trajectory["points"][0]["positions"].size(), 6u);
  EXPECT_DOUBLE_EQ(trajectory["points"][0]["time_from_start"].get<double>(), 0.0);
  EXPECT_TRUE(report["parameters"].contains("units"));
  for (const char* file : {"segmentation.json", "clusters.ply", "path.json", "path.ply", "viewpoints.json",
                           "viewpoints.ply"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / file)) << file;
  }
  const auto path = nlohmann::json::parse(test::read_text(dir / "out" / "path.json"));
  EXPECT_EQ(path["closed"], true);
  EXPECT_GE(path["gap_pct"].get<double>(), 0.0);
  EXPECT_EQ(path["order"].size(), report["segment"]["num_clusters"].get<std::size_t>());

  const CliRun again = run("plan " + (dir / "part.stl").string() + " -o " + out, dir);
  EXPECT_EQ(again.code, exit_code(ErrorKind::kOutputExists));
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
  // --force writes into the folder: its own files are replaced whole, other
  // files are left alone.
  test::write_text(dir / "out" / "notes.txt", "the operator's notes");
  test::write_text(dir / "out" / "report.json", "not json");
  const CliRun forced = run("plan --force " + (dir / "part.stl").string() + " -o " + out, dir);
  EXPECT_EQ(forced.code, 0) << forced.err;
  EXPECT_EQ(test::read_text(dir / "out" / "notes.txt"), "the operator's notes");
  EXPECT_EQ(nlohmann::json::parse(test::read_text(dir / "out" / "report.json"))["tool"], "coverpath");
  // No temporary files left behind.
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
  test::write_text(dir / "file", "x");
  const CliRun start_closed = run("plan --force --start 1 " + (dir / "part.stl").string() + " -o " + out, dir);
  EXPECT_EQ(start_closed.code, exit_code(ErrorKind::kInvalidOption)) << start_closed.err;
  const CliRun open = run("tour --force --open --start 1 " + (dir / "part.stl").string() + " -o " + out, dir);
  EXPECT_EQ(open.code, 0) << open.err;
  EXPECT_EQ(nlohmann::json::parse(test::read_text(dir / "out" / "path.json"))["order"][0], 1);
  // tour can start from an existing segmentation and keeps its clusters.
  fs::copy_file(dir / "out" / "segmentation.json", dir / "seg.json");
  const CliRun reuse = run("tour --force --segmentation " + (dir / "seg.json").string() + " " +
                               (dir / "part.stl").string() + " -o " + out, dir);
  EXPECT_EQ(reuse.code, 0) << reuse.err;
  const auto a = nlohmann::json::parse(test::read_text(dir / "seg.json"));
  const auto b = nlohmann::json::parse(test::read_text(dir / "out" / "segmentation.json"));
  EXPECT_EQ(a["face_cluster"], b["face_cluster"]);
  test::write_text(dir / "bad.json", "{\"face_cluster\": [0, 1]}");
  const CliRun bad = run("tour --force --segmentation " + (dir / "bad.json").string() + " " +
                             (dir / "part.stl").string() + " -o " + out, dir);
  EXPECT_EQ(bad.code, exit_code(ErrorKind::kMalformedFile)) << bad.err;
  EXPECT_NE(bad.err.find("bad.json"), std::string::npos) << bad.err;
  test::write_text(dir / "cell.yaml", "tool: {lenght: 0.2}\n");
  const CliRun bad_cell = run("robot --force --cell " + (dir / "cell.yaml").string() + " " + (dir / "part.stl").string() +
                                  " -o " + (dir / "cell-out").string(), dir);
  EXPECT_EQ(bad_cell.code, exit_code(ErrorKind::kBadCell)) << bad_cell.err;
  EXPECT_NE(bad_cell.err.find("tool.lenght"), std::string::npos) << bad_cell.err;
  EXPECT_FALSE(fs::exists(dir / "cell-out"));  // refused before the output folder is made
  const CliRun not_dir = run("plan " + (dir / "part.stl").string() + " -o " + (dir / "file").string(), dir);
  EXPECT_EQ(not_dir.code, exit_code(ErrorKind::kOutputFailed));
}

TEST_F(Cli, Table1HarnessRunsEveryMethodOnTwoMeshes) {
  test::write_stl_binary(dir / "ball.stl", test::make_icosphere(3, 20.0));  // mm
  test::write_stl_binary(dir / "box.stl", test::make_cube(30.0));
  const std::string out = (dir / "t1").string();
  const CliRun r = run("-q bench table1 " + (dir / "ball.stl").string() + " " + (dir / "box.stl").string() + " -o " + out, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_text(dir / "t1" / "table1.json"));
  ASSERT_EQ(j["rows"].size(), 12u);  // 6 methods × 2 meshes
  std::size_t ours = 0;
  for (const auto& row : j["rows"]) {
    EXPECT_LE(row["coverage_pct"].get<double>(), 100.0);
    EXPECT_LE(row["overlap_pct"].get<double>(), row["coverage_pct"].get<double>());
    const std::string method = row["method"];
    if (method == "l1n") ours = row["viewpoints"];
    if (method == "bl") {
      EXPECT_EQ(row["viewpoints"].get<std::size_t>(), ours);
    } else if (method == "bl3") {
      EXPECT_EQ(row["viewpoints"].get<std::size_t>(), 3 * ours);
    }
    EXPECT_EQ(row.contains("energy_history"), method[0] == 'l') << method;
  }
  const std::string md = test::read_text(dir / "t1" / "table1.md");
  EXPECT_NE(md.find("| ball.stl |"), std::string::npos);
  EXPECT_NE(md.find("| box.stl |"), std::string::npos);
  EXPECT_NE(md.find("Coverage l1n"), std::string::npos);
  // Beyond Table I: each mesh planned to the coverage target.
  ASSERT_EQ(j["coverage_target"].size(), 2u);
  for (const auto& row : j["coverage_target"]) {
    EXPECT_EQ(row["method"], "shape");
    EXPECT_GE(row["planned_or_unblowable_pct"].get<double>(), 99.5) << row["mesh"];
    EXPECT_LE(row["planned_coverage_pct"].get<double>(), row["coverage_pct"].get<double>() + 1e-9);
    EXPECT_TRUE(row["delivered_coverage_pct"].is_null());  // no --delivered
  }
  EXPECT_NE(md.find("## Beyond Table I: the coverage target"), std::string::npos);
  // With 0 the table is the paper's alone, and its rows do not change.
  const CliRun paper = run("-q bench table1 --coverage-target 0 " + (dir / "ball.stl").string() + " " +
                               (dir / "box.stl").string() + " -o " + (dir / "t0").string(), dir);
  ASSERT_EQ(paper.code, 0) << paper.err;
  const auto j0 = nlohmann::json::parse(test::read_text(dir / "t0" / "table1.json"));
  EXPECT_FALSE(j0.contains("coverage_target"));
  for (std::size_t k = 0; k < j0["rows"].size(); ++k) {
    EXPECT_EQ(j0["rows"][k]["coverage_pct"], j["rows"][k]["coverage_pct"]);
    EXPECT_EQ(j0["rows"][k]["rsd_pct"], j["rows"][k]["rsd_pct"]);
  }
}

TEST_F(Cli, ViewWritesOneViewpointPerClusterWithEveryKey) {
  test::write_stl_binary(dir / "part.stl", test::make_icosphere(3, 25.0));  // a 5 cm ball in mm
  const std::string out = (dir / "out").string();
  const CliRun r = run("view --clusters 30 --standoff 0.04 " + (dir / "part.stl").string() + " -o " + out, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "path.json"));  // view does not plan a tour
  const auto v = nlohmann::json::parse(test::read_text(dir / "out" / "viewpoints.json"));
  EXPECT_DOUBLE_EQ(v["standoff_m"].get<double>(), 0.04);
  EXPECT_GT(v["nozzle_radius_m"].get<double>(), 0.0);
  ASSERT_GE(v["candidate_rays"]["directions"].size(), 1u);
  EXPECT_EQ(v["candidate_rays"]["directions"][0], nlohmann::json::array({0.0, 0.0, 1.0}));
  const auto report = nlohmann::json::parse(test::read_text(dir / "out" / "report.json"));
  // 30 segmented, and fill-in viewpoints up to the coverage target, less
  // those then redundant.
  const auto fill_in = report["view"]["fill_in"]["viewpoints"].get<std::size_t>();
  const auto redundant = report["metrics"]["redundant_viewpoints"].get<std::size_t>();
  ASSERT_EQ(v["viewpoints"].size(), 30u + fill_in - redundant);
  EXPECT_EQ(report["segment"]["num_clusters"].get<std::size_t>(), 30u + fill_in - redundant);
  EXPECT_GE(report["metrics"]["planned_or_unblowable_pct"].get<double>(), 99.5);
  EXPECT_TRUE(report["metrics"]["coverage_target_met"].get<bool>());
  for (const auto& e : v["viewpoints"]) {
    for (const char* key : {"cluster", "surface_point", "normal", "position", "direction", "quaternion_xyzw",
                            "status", "ray_angle_rad", "jet_visibility"}) {
      EXPECT_TRUE(e.contains(key)) << key;
    }
    EXPECT_EQ(e["status"], "clear");  // a ball hides nothing from itself
    Eigen::Vector3d p, z;
    for (int k = 0; k < 3; ++k) {
      p[k] = e["position"][k].get<double>() - e["surface_point"][k].get<double>();
      z[k] = e["normal"][k].get<double>();
    }
    EXPECT_NEAR(p.norm(), 0.04, 1e-9);
    EXPECT_NEAR((p.normalized() - z).norm(), 0.0, 1e-9);
    EXPECT_GT(e["jet_visibility"].get<double>(), 0.99);
  }
  EXPECT_EQ(report["view"]["clear"], 30 + fill_in - redundant);
  EXPECT_TRUE(report["timings_s"].contains("viewpoints"));
  const std::string ply = test::read_text(dir / "out" / "viewpoints.ply");
  const std::size_t n = 30 + fill_in - redundant;
  EXPECT_NE(ply.find("element vertex " + std::to_string(2 * n) + "\n"), std::string::npos);
  EXPECT_NE(ply.find("element edge " + std::to_string(n) + "\n"), std::string::npos);
  // A cap angle outside (0, pi/2) is refused before any work.
  const CliRun bad = run("view --force --cap-angle 2 " + (dir / "part.stl").string() + " -o " + out, dir);
  EXPECT_EQ(bad.code, exit_code(ErrorKind::kInvalidOption)) << bad.err;
  EXPECT_NE(bad.err.find("--cap-angle"), std::string::npos) << bad.err;
}

// Distance from p to triangle f of `mesh` (the closest point by clamping to
// the edges where the projection falls outside).
double distance_to_face(const TriMesh& mesh, std::int32_t f, const Eigen::Vector3d& p) {
  const Eigen::Vector3d a = mesh.vertex(mesh.faces()(f, 0)), b = mesh.vertex(mesh.faces()(f, 1)),
                        c = mesh.vertex(mesh.faces()(f, 2));
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  const Eigen::Vector3d q = p - n.dot(p - a) * n;
  const auto inside = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) { return (v - u).cross(q - u).dot(n) >= 0; };
  if (inside(a, b) && inside(b, c) && inside(c, a)) return (p - q).norm();
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
    const double t = std::clamp((p - u).dot(v - u) / (v - u).squaredNorm(), 0.0, 1.0);
    best = std::min(best, (p - (u + t * (v - u))).norm());
  }
  return best;
}

// docs/artifacts.md: with --repair, face ids in the artifacts index the file's
// faces, not the repaired mesh's. A file whose first faces are a duplicate and
// a degenerate one (both dropped) shifts every index by two.
// A part as scans come: repeated faces, fins on edges, zero-area slivers,
// and small separate pieces round it. `plan` takes it without --repair and
// gives a finite tour, close to its bound, that hops only between pieces.
TEST_F(Cli, PlanTakesAPartWithInjectedDefectsAsItIs) {
  const TriMesh ball = test::make_icosphere(3, 20.0);  // mm
  Vertices v = ball.vertices();
  Faces f = ball.faces();
  for (int k = 0; k < 3; ++k) {  // three 3 mm pieces beside it
    const TriMesh piece = test::make_icosphere(1, 3.0);
    const auto base = static_cast<int>(v.rows()), first = static_cast<int>(f.rows());
    v.conservativeResize(base + piece.num_vertices(), 3);
    v.bottomRows(piece.num_vertices()) = piece.vertices().rowwise() + Eigen::RowVector3d(30.0 + 10.0 * k, 0.0, 0.0);
    f.conservativeResize(first + piece.num_faces(), 3);
    f.bottomRows(piece.num_faces()) = piece.faces().array() + base;
  }
  const test::DefectMesh dirty =
      test::inject_defects(TriMesh(v, f), {.duplicates = 0.05, .fins = 0.02, .slivers = 0.02, .seed = 11});
  test::write_ply_binary(dir / "scan.ply", dirty.mesh);
  const CliRun r = run("-q plan " + (dir / "scan.ply").string() + " -o " + (dir / "out").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::read_text(dir / "out" / "report.json"));
  const auto path = nlohmann::json::parse(test::read_text(dir / "out" / "path.json"));
  EXPECT_GT(report["tour"]["duplicate_patch_faces"].get<std::int64_t>(), 0);
  EXPECT_EQ(path["unreachable_pairs"], 0);
  const double length = path["length_m"], on_surface = path["on_surface_m"], in_air = path["in_air_m"];
  EXPECT_TRUE(std::isfinite(length));
  EXPECT_NEAR(length, on_surface + in_air, 1e-9 * length);
  EXPECT_GE(path["gap_pct"].get<double>(), 0.0);
  EXPECT_LT(path["gap_pct"].get<double>(), 1.0);
  ASSERT_EQ(path["parts"].size(), 4u);
  EXPECT_EQ(path["hops"], 4);  // between the four pieces, closed
  for (const auto& part : path["parts"]) EXPECT_EQ(part["hops"], 0) << "part " << part["part"];
  EXPECT_GT(report["robot"]["kept_viewpoints"].get<int>(), 0);
}

// The defects of the defect matrix, injected into `clean` one at a time and
// then all at once; sizes are taken from its bounding box, so any part will do.
std::vector<std::pair<std::string, TriMesh>> defect_cases(const TriMesh& clean) {
  const Eigen::AlignedBox3d box = clean.bounding_box();
  const double r = 0.5 * box.sizes().maxCoeff();
  const Eigen::Vector3d mid = box.center();
  auto with = [](const TriMesh& a, const Vertices& v, const Faces& f) {
    Vertices vv = a.vertices();
    Faces ff = a.faces();
    const auto base = static_cast<std::int32_t>(vv.rows());
    vv.conservativeResize(vv.rows() + v.rows(), 3);
    vv.bottomRows(v.rows()) = v;
    ff.conservativeResize(ff.rows() + f.rows(), 3);
    ff.bottomRows(f.rows()) = f.array() + base;
    return TriMesh(vv, ff);
  };
  auto keep_faces = [](const TriMesh& m, const std::function<bool(const Eigen::Vector3d&)>& keep, bool flip) {
    Faces f(m.num_faces(), 3);
    std::int32_t n = 0;
    for (std::int32_t k = 0; k < m.num_faces(); ++k) {
      const bool in = keep(m.centroid(k));
      if (!flip && !in) continue;
      f.row(n) = m.faces().row(k);
      if (flip && !in) std::swap(f(n, 1), f(n, 2));  // `keep` false: turned over
      ++n;
    }
    f.conservativeResize(n, 3);
    return TriMesh(m.vertices(), f);
  };
  // Hundreds of tiny pieces: 300 triangles of 1/200 of the part beside it.
  const double crumb = r / 100.0;
  Vertices crumbs_v(900, 3);
  Faces crumbs_f(300, 3);
  for (int k = 0; k < 300; ++k) {
    const Eigen::RowVector3d at = box.max().transpose() + Eigen::RowVector3d(0.5 * r + 5 * crumb * (k % 20), 5 * crumb * (k / 20), 0.0);
    crumbs_v.row(3 * k) = at;
    crumbs_v.row(3 * k + 1) = at + Eigen::RowVector3d(crumb, 0.0, 0.0);
    crumbs_v.row(3 * k + 2) = at + Eigen::RowVector3d(0.0, crumb, 0.0);
    crumbs_f.row(k) << 3 * k, 3 * k + 1, 3 * k + 2;
  }
  // A copy mirrored through the highest vertex: it touches the part there
  // alone (a non-manifold vertex).
  Eigen::Index highest = 0;
  clean.vertices().col(2).maxCoeff(&highest);
  const Eigen::RowVector3d top = clean.vertices().row(highest);
  const Vertices touching = ((-clean.vertices()).rowwise() + 2.0 * top);
  auto inverted = [&](const Eigen::Vector3d& c) { return c.x() < mid.x() + 0.5 * r; };
  auto open = [&](const Eigen::Vector3d& c) { return c.z() < box.max().z() - 0.2 * box.sizes().z(); };
  return {
      {"duplicate faces", test::inject_defects(clean, {.duplicates = 0.1}).mesh},
      {"zero-area and needle faces", test::inject_defects(clean, {.slivers = 0.1}).mesh},
      {"non-manifold fins", test::inject_defects(clean, {.fins = 0.05}).mesh},
      {"a non-manifold vertex", with(clean, touching, clean.faces())},
      {"300 tiny components", with(clean, crumbs_v, crumbs_f)},
      {"an inverted patch", keep_faces(clean, inverted, true)},
      {"an open boundary", keep_faces(clean, open, false)},
      {"self-intersections", with(clean, clean.vertices().rowwise() + Eigen::RowVector3d(0.5 * r, 0.0, 0.0), clean.faces())},
      {"1 km away", TriMesh(clean.vertices().rowwise() + Eigen::RowVector3d(1e6, 0.0, 0.0), clean.faces())},
      {"scaled by 1e-3", TriMesh(clean.vertices() * 1e-3, clean.faces())},
      {"scaled by 1e3", TriMesh(clean.vertices() * 1e3, clean.faces())},
      {"everything at once",
       test::inject_defects(with(keep_faces(keep_faces(clean, open, false), inverted, true), crumbs_v, crumbs_f),
                            {.duplicates = 0.05, .fins = 0.02, .slivers = 0.05, .seed = 3})
           .mesh},
  };
}

// Every figure in report.json is true or absent (issue 16): no null but
// where docs/artifacts.md says one stands for "undefined" (a genus of a
// mesh that is not a closed surface), every share of area in [0, 100],
// every time and count non-negative. Returns the paths that break it.
std::vector<std::string> report_problems(const nlohmann::json& node, const std::string& path = "",
                                         const std::string& key = "") {
  std::vector<std::string> problems;
  if (node.is_object()) {
    for (const auto& [k, v] : node.items()) {
      const auto sub = report_problems(v, path + "." + k, k);
      problems.insert(problems.end(), sub.begin(), sub.end());
    }
    return problems;
  }
  if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      const auto sub = report_problems(node[i], path + "[" + std::to_string(i) + "]", key);
      problems.insert(problems.end(), sub.begin(), sub.end());
    }
    return problems;
  }
  auto ends = [&](const std::string& tail) { return key.size() >= tail.size() && key.compare(key.size() - tail.size(), tail.size(), tail) == 0; };
  if (node.is_null()) {
    if (key != "genus") problems.push_back(path + " is null");
    return problems;
  }
  if (!node.is_number()) return problems;
  const double v = node.get<double>();
  // A relative spread or a gap to a bound may pass 100 %.
  const bool share = ends("_pct") && key != "rsd_pct" && key != "gap_pct" && key != "tour_gap_pct";
  if (share && !(v >= 0.0 && v <= 100.0)) problems.push_back(path + " = " + std::to_string(v) + " is not a share");
  if ((ends("_s") || ends("seconds") || key.rfind("num_", 0) == 0 || ends("_count") || ends("_faces")) && !(v >= 0.0)) {
    problems.push_back(path + " = " + std::to_string(v) + " is negative");
  }
  return problems;
}

// `plan` on `mesh` (written as `file`, numbers in mm) either finishes within
// `seconds` with artifacts whose figures hold (finite, shares within
// [0, 100], report.json and no marker) or stops with a documented error
// naming the file; never a signal, an internal error or a hang.
void expect_plan_or_clear_refusal(const std::string& defect, const TriMesh& mesh, const fs::path& file,
                                  const fs::path& out, const test::TempDir& dir, int seconds) {
  static const std::set<int> documented{10, 11, 12, 13, 14, 15, 16, 17, 20, 21, 22, 23, 24};
  test::write_ply_binary(file, mesh);
  const auto start = std::chrono::steady_clock::now();
  const CliRun run_result =
      run("-q plan " + file.string() + " -o " + out.string(), dir, "timeout -s KILL " + std::to_string(seconds) + " ");
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const int code = run_result.code;
  std::printf("[defects] %-28s %7d faces: exit %d in %.1f s%s%s\n", defect.c_str(), mesh.num_faces(), code, took,
              code == 0 ? "" : ", ", code == 0 ? "" : run_result.err.substr(0, 160).c_str());
  if (code != 0) {
    EXPECT_TRUE(documented.contains(code)) << code << ": " << run_result.err;
    EXPECT_NE(run_result.err.find(file.string()), std::string::npos) << run_result.err;
    EXPECT_EQ(run_result.err.find("internal error"), std::string::npos) << run_result.err;
    return;
  }
  ASSERT_TRUE(fs::exists(out / "report.json"));
  EXPECT_FALSE(fs::exists(out / "INCOMPLETE.txt"));
  const auto report = nlohmann::json::parse(test::read_text(out / "report.json"));
  for (const std::string& problem : report_problems(report)) ADD_FAILURE() << "report.json: " << problem;
  for (const char* key : {"coverage_pct", "overlap_pct", "planned_coverage_pct", "delivered_coverage_pct"}) {
    ASSERT_TRUE(report["metrics"].contains(key)) << key;
    const double v = report["metrics"][key].get<double>();
    EXPECT_TRUE(std::isfinite(v) && v >= 0.0 && v <= 100.0) << key << " " << v;
  }
  EXPECT_TRUE(std::isfinite(report["tour"]["length_m"].get<double>()));
  EXPECT_TRUE(std::isfinite(report["robot"]["execution_s"].get<double>()));
  for (const char* name : {"trajectory.json", "viewpoints.json", "path.json", "segmentation.json"}) {
    EXPECT_TRUE(nlohmann::json::accept(test::read_text(out / name))) << name;
  }
}

// The defect matrix (issue 16): a 4 cm ball in mm with one defect at a
// time, then all of them together, each within 60 s.
TEST_F(Cli, EveryInjectedDefectPlansOrIsRefusedClearly) {
  const auto cases = defect_cases(test::make_icosphere(3, 20.0));
  for (std::size_t k = 0; k < cases.size(); ++k) {
#ifdef COVERPATH_TEST_SANITIZED
    if (k % 3 != 0 && k + 1 != cases.size()) continue;  // the sanitizers are slow: a third, and everything at once
#endif
    const auto& [defect, mesh] = cases[k];
    SCOPED_TRACE(defect);
    expect_plan_or_clear_refusal(defect, mesh, dir / ("defect" + std::to_string(k) + ".ply"),
                                 dir / ("defect" + std::to_string(k)), dir, 60);
  }
}

#ifndef COVERPATH_TEST_SANITIZED  // a whole plan of a printed part: minutes under the sanitizers
// The same on a real printed part (8,202 faces, mm): every defect at once.
TEST_F(Cli, ASharedPartWithEveryDefectPlansOrIsRefusedClearly) {
  const fs::path catalogue = test::catalogue_dir();
  if (catalogue.empty()) GTEST_SKIP() << test::kNoCatalogue;
  const LoadedMesh part = read_mesh(catalogue / "prusa_x_end_motor.stl", {.units = Units::kMillimetres});
  const TriMesh mm(part.mesh.vertices() * 1e3, part.mesh.faces());
  const auto cases = defect_cases(mm);
  const auto& [defect, mesh] = cases.back();
  ASSERT_EQ(defect, "everything at once");
  expect_plan_or_clear_refusal("x_end_motor, " + defect, mesh, dir / "part.ply", dir / "part", dir, 240);
}
#endif

TEST_F(Cli, RepairedRunsIndexTheFilesFaces) {
  const TriMesh ball = test::make_icosphere(2, 20.0);  // mm
  Faces faces(ball.num_faces() + 2, 3);
  faces.row(0) = ball.faces().row(5);
  faces.row(1) << 0, 0, 1;
  faces.bottomRows(ball.num_faces()) = ball.faces();
  const TriMesh dirty(ball.vertices(), faces);
  test::write_ply_binary(dir / "dirty.ply", dirty);
  const CliRun r = run("-q tour --repair --clusters 20 " + (dir / "dirty.ply").string() + " -o " + (dir / "out").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto path = nlohmann::json::parse(test::read_text(dir / "out" / "path.json"));
  const auto seg = nlohmann::json::parse(test::read_text(dir / "out" / "segmentation.json"));
  ASSERT_EQ(seg["face_cluster"].size(), static_cast<std::size_t>(dirty.num_faces()));
  ASSERT_EQ(path["polyline"].size(), path["polyline_faces"].size());
  ASSERT_GT(path["polyline"].size(), 20u);
  for (std::size_t i = 0; i < path["polyline"].size(); ++i) {
    const std::int32_t f = path["polyline_faces"][i];
    ASSERT_GE(f, 2) << "point " << i << " names a face the repair dropped";
    ASSERT_LT(f, dirty.num_faces());
    const Eigen::Vector3d p(path["polyline"][i][0].get<double>(), path["polyline"][i][1].get<double>(),
                            path["polyline"][i][2].get<double>());
    EXPECT_LT(distance_to_face(dirty, f, 1e3 * p), 1e-6) << "point " << i << " is not on file face " << f;
  }
}

// The wall times docs/artifacts.md lists (every other byte is reproducible).
void drop_wall_times(nlohmann::json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      const std::string& key = it.key();
      if (key == "timings_s" || key == "resources" || key == "seconds" || key == "checks_per_second" ||
          (key.size() > 8 && key.compare(key.size() - 8, 8, "_seconds") == 0)) {
        it = j.erase(it);
      } else {
        drop_wall_times(*it);
        ++it;
      }
    }
  } else if (j.is_array()) {
    for (auto& e : j) drop_wall_times(e);
  }
}

// Two output folders hold the same artifacts, byte for byte but for the wall
// times in report.json and in the copy report.html embeds.
void expect_same_artifacts(const fs::path& a, const fs::path& b) {
  std::set<std::string> names_a, names_b;
  for (const auto& e : fs::directory_iterator(a)) names_a.insert(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(b)) names_b.insert(e.path().filename().string());
  ASSERT_EQ(names_a, names_b);
  const std::string open_data = "<script type=\"application/json\" id=\"coverpath-data\">";
  for (const std::string& name : names_a) {
    SCOPED_TRACE(name);
    std::string x = test::read_text(a / name), y = test::read_text(b / name);
    if (name == "report.json") {
      auto jx = nlohmann::json::parse(x), jy = nlohmann::json::parse(y);
      drop_wall_times(jx);
      drop_wall_times(jy);
      EXPECT_TRUE(jx == jy) << nlohmann::json::diff(jx, jy).dump().substr(0, 2000);
    } else if (name == "report.html") {
      const std::size_t bx = x.find(open_data), by = y.find(open_data);
      ASSERT_NE(bx, std::string::npos);
      ASSERT_NE(by, std::string::npos);
      const std::size_t ex = x.find("</script>", bx), ey = y.find("</script>", by);
      auto jx = nlohmann::json::parse(x.substr(bx + open_data.size(), ex - bx - open_data.size()));
      auto jy = nlohmann::json::parse(y.substr(by + open_data.size(), ey - by - open_data.size()));
      drop_wall_times(jx);
      drop_wall_times(jy);
      EXPECT_TRUE(jx == jy) << nlohmann::json::diff(jx, jy).dump().substr(0, 2000);
      EXPECT_TRUE(x.substr(0, bx) == y.substr(0, by)) << "the page before the data block differs";
      EXPECT_TRUE(x.substr(ex) == y.substr(ey)) << "the page after the data block differs";
    } else {
      EXPECT_TRUE(x == y) << "differs (" << x.size() << " and " << y.size() << " bytes)";
    }
  }
}

// docs/artifacts.md: the same input and seed give the same bytes, for any
// thread count. The Bunny through every stage, on one thread and on two.
// SIGTERM at moments through a plan (of about a second) from its start: the run ends
// at once (the time is printed) with exit code 143, and its folder holds only whole
// artifacts (no temporary file, every JSON parses, every PLY header ends)
// and the marker that says it was stopped, without report.json; a run that
// had finished holds report.json and no marker.
TEST_F(Cli, ASignalEndsAPlanAtOnceAndLeavesOnlyWholeArtifacts) {
  const fs::path mesh = dir / "ball.ply";
  test::write_ply_binary(mesh, test::make_icosphere(4, 0.05));
  const std::string cli = test::cli_path().string();
  int stopped = 0;
  double worst = 0.0;  // printed, not asserted (no test asserts a wall time); a hang fails at 10 s
  // Each delay counts from the run's start (its report.json removed), not
  // from the fork: a loaded machine, or ASan's loader, can take longer to
  // reach main() than the plan takes to run.
  for (const int ms : {0, 20, 80, 160, 300, 450, 600}) {
    // The folder of an earlier plan, run again with --force: its report.json
    // must not outlive the new run's start.
    const fs::path out = dir / ("out" + std::to_string(ms));
    fs::create_directory(out);
    test::write_text(out / "report.json", "{}");
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, STDOUT_FILENO);
      ::dup2(null, STDERR_FILENO);
      ::execl(cli.c_str(), "coverpath", "plan", mesh.c_str(), "--units", "m", "--clusters", "120", "--force", "-o",
              out.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const auto forked = std::chrono::steady_clock::now();
    while (fs::exists(out / "report.json") && std::chrono::steady_clock::now() - forked < std::chrono::seconds(20)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    ::kill(pid, SIGTERM);
    const auto sent = std::chrono::steady_clock::now();
    int status = 0;
    while (::waitpid(pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() - sent > std::chrono::seconds(10)) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        FAIL() << "still running 10 s after SIGTERM at " << ms << " ms";
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
    if (WIFSIGNALED(status)) {
      // Before main() (the loader still at work): nothing can have started.
      EXPECT_EQ(test::read_text(out / "report.json"), "{}") << "ended by signal " << WTERMSIG(status) << " at " << ms;
      continue;
    }
    ASSERT_TRUE(WIFEXITED(status));
    const int code = WEXITSTATUS(status);
    ASSERT_TRUE(code == 143 || code == 0) << code << " at " << ms << " ms";
    if (code == 143) {
      ++stopped;
      worst = std::max(worst, took);
      if (fs::exists(out / "INCOMPLETE.txt")) {
        EXPECT_NE(test::read_text(out / "INCOMPLETE.txt").find("stopped by SIGTERM"), std::string::npos);
        EXPECT_FALSE(fs::exists(out / "report.json")) << ms;
      } else {  // stopped before it began: the folder as it was
        EXPECT_EQ(test::read_text(out / "report.json"), "{}") << ms;
      }
    } else {
      EXPECT_FALSE(fs::exists(out / "INCOMPLETE.txt")) << ms;
      EXPECT_TRUE(fs::exists(out / "report.json")) << ms;
    }
    if (!fs::exists(out)) continue;
    for (const auto& entry : fs::directory_iterator(out)) {
      const std::string name = entry.path().filename().string();
      EXPECT_NE(name.front(), '.') << "a temporary file is left: " << name;
      const std::string text = test::read_text(entry.path());
      if (entry.path().extension() == ".json") {
        EXPECT_TRUE(nlohmann::json::accept(text)) << name << " at " << ms << " ms";
      } else if (entry.path().extension() == ".ply") {
        EXPECT_NE(text.find("end_header"), std::string::npos) << name;
      }
    }
  }
  EXPECT_GE(stopped, 3);
  std::printf("[stop] %d runs stopped by SIGTERM, the slowest ended %.3f s after it\n", stopped, worst);
}

// Jobs that cannot make sense are refused at once (exit 24; the times are
// printed), naming the fix: a unit-less part read as metres and far coarser than the
// nozzle, and a part larger across than the arm reaches. Each fix is taken.
TEST_F(Cli, ImpossibleJobsAreRefusedAtOnce) {
  test::write_ply_binary(dir / "coarse.ply", test::make_icosphere(1, 0.5));  // 80 faces, 1 m across, no units
  test::write_ply_binary(dir / "large.ply", test::make_icosphere(5, 0.45));  // 20,480 faces, 0.9 m across
  auto timed = [&](const std::string& args) {
    const auto start = std::chrono::steady_clock::now();
    CliRun r = run(args, dir);
    return std::make_pair(r, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  };
  const std::string coarse = (dir / "coarse.ply").string(), large = (dir / "large.ply").string();
  {
    const auto [r, seconds] = timed("plan " + coarse + " -o " + (dir / "a").string());
    EXPECT_EQ(r.code, exit_code(ErrorKind::kRefused)) << r.err;
    EXPECT_NE(r.err.find("--units mm"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(coarse), std::string::npos) << r.err;
    EXPECT_TRUE(!fs::exists(dir / "a") || fs::is_empty(dir / "a"));
    std::printf("[preflight] coarse unit-less part refused in %.3f s\n", seconds);
  }
  {
    const auto [r, seconds] = timed("-q segment --units m " + coarse + " -o " + (dir / "b").string());
    EXPECT_EQ(r.code, 0) << r.err;  // given units: planned, one cluster per face
  }
  {
    const auto [r, seconds] = timed("robot " + large + " -o " + (dir / "c").string());
    EXPECT_EQ(r.code, exit_code(ErrorKind::kRefused)) << r.err;
    EXPECT_NE(r.err.find("--beyond-reach"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--units"), std::string::npos) << r.err;
    std::printf("[preflight] part beyond the arm's reach refused in %.3f s\n", seconds);
  }
  {
    const auto [r, seconds] = timed("robot --beyond-reach " + large + " -o " + (dir / "d").string());
    EXPECT_NE(r.code, exit_code(ErrorKind::kRefused)) << r.err;  // past the preflight (the arm at home then hits it)
  }
  {
    const auto [r, seconds] = timed("-q segment " + large + " -o " + (dir / "e").string());
    EXPECT_EQ(r.code, 0) << r.err;  // no robot stage: its size is no reason to refuse
  }
  // More work than the budget: a 6 cm ball with the paper's eight-rotation
  // search in 25 setup candidates, against a budget set low.
  test::write_ply_binary(dir / "ball.ply", test::make_icosphere(3, 0.03));
  test::write_text(dir / "search.yaml", "free_roll: false\nrotation_steps: 8\nsetups: auto\n");
  const std::string ball = (dir / "ball.ply").string() + " --units m --cell " + (dir / "search.yaml").string();
  {
    const auto [r, seconds] = timed("robot " + ball + " --max-work 5000 -o " + (dir / "f").string());
    EXPECT_EQ(r.code, exit_code(ErrorKind::kRefused)) << r.err;
    EXPECT_NE(r.err.find("x 8 rotations x 25 setup candidates"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--max-work"), std::string::npos) << r.err;
    EXPECT_TRUE(!fs::exists(dir / "f") || fs::is_empty(dir / "f"));
    std::printf("[preflight] work beyond --max-work refused in %.3f s\n", seconds);
  }
  {
    // Within the budget it plans, and report.json says what was weighed.
    const auto [r, seconds] = timed("-q robot " + (dir / "ball.ply").string() + " --units m --clusters 12 -o " +
                                    (dir / "g").string());
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json report = nlohmann::json::parse(test::read_text(dir / "g" / "report.json"));
    const nlohmann::json& weighed = report.at("preflight");
    EXPECT_EQ(weighed.at("viewpoints_estimate").get<int>(), 12);
    EXPECT_EQ(weighed.at("rotations").get<int>(), 1);  // free roll
    EXPECT_EQ(weighed.at("setup_candidates").get<int>(), 1);
    EXPECT_DOUBLE_EQ(weighed.at("ray_poses").get<double>(), 12.0 * weighed.at("candidate_rays").get<double>());
    EXPECT_LE(weighed.at("ray_poses").get<double>(), weighed.at("max_work").get<double>());
  }
}

// A run that finishes leaves no marker, nor does one that fails before
// writing any artifact.
TEST_F(Cli, TheMarkerSaysWhetherTheFolderIsAWholePlan) {
  const fs::path mesh = dir / "ball.ply";
  test::write_ply_binary(mesh, test::make_icosphere(3, 0.03));
  const CliRun done = run("-q plan " + mesh.string() + " --units m --clusters 24 --paper -o " + (dir / "out").string(), dir);
  ASSERT_EQ(done.code, 0) << done.err;
  EXPECT_TRUE(fs::exists(dir / "out" / "report.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "INCOMPLETE.txt"));
  // Refused after the folder was prepared (the cell), before any artifact: nothing left behind.
  test::write_text(dir / "bad.yaml", "dwell_s: -1\n");
  const CliRun bad = run("-q plan " + mesh.string() + " --units m --clusters 24 --cell " + (dir / "bad.yaml").string() +
                             " -o " + (dir / "fresh").string(), dir);
  EXPECT_NE(bad.code, 0);
  EXPECT_TRUE(!fs::exists(dir / "fresh") || fs::is_empty(dir / "fresh"));
}

TEST_F(Cli, PlanArtifactsAreByteIdenticalOnOneAndTwoThreadsAndUnderLoad) {
  const fs::path catalogue = test::catalogue_dir();
  if (catalogue.empty()) GTEST_SKIP() << test::kNoCatalogue;
#ifdef COVERPATH_TEST_SANITIZED
  // The sanitizers are slow: the Bunny's unit-less low-resolution version, at 10 cm.
  const std::string bunny = (catalogue / "tiny_bunny_closed.ply").string() + " --units cm";
#else
  const std::string bunny = (catalogue / "bun_zipper.ply").string();
#endif
  // The two wall-time safety nets opened wide, so that a slow or busy test
  // machine cannot cut a search short (each would warn if it did).
  test::write_text(dir / "cell.yaml", "planner_time_s: 600\n");
  const std::string nets = " --tour-time-s 600 --cell " + (dir / "cell.yaml").string() + " ";
  const CliRun one = run("-q --threads 1 plan" + nets + bunny + " -o " + (dir / "one").string(), dir);
  ASSERT_EQ(one.code, 0) << one.err;
  const CliRun two = run("-q --threads 2 plan" + nets + bunny + " -o " + (dir / "two").string(), dir);
  ASSERT_EQ(two.code, 0) << two.err;
  expect_same_artifacts(dir / "one", dir / "two");
  {
    // Under heavy load: as many spinning threads as cores beside the plan.
    std::atomic<bool> busy{true};
    std::vector<std::thread> load;
    for (unsigned k = 0; k < std::max(2u, std::thread::hardware_concurrency()); ++k) {
      load.emplace_back([&busy] {
        volatile double x = 1.0;
        while (busy.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
      });
    }
    const CliRun loaded = run("-q --threads 2 plan" + nets + bunny + " -o " + (dir / "loaded").string(), dir);
    busy = false;
    for (std::thread& t : load) t.join();
    ASSERT_EQ(loaded.code, 0) << loaded.err;
    expect_same_artifacts(dir / "one", dir / "loaded");
  }
  // And the comparison can fail: a different seed is a different plan.
  const CliRun other = run("-q plan --seed 2 " + bunny + " -o " + (dir / "seed2").string(), dir);
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_NE(test::read_text(dir / "one" / "segmentation.json"), test::read_text(dir / "seed2" / "segmentation.json"));
}

// Every catalogue mesh through `coverpath view`, with one viewpoint per
// cluster and a status for each. `method` is "--paper" for all of them, or
// the default (fill-in up to the target) for the files up to `max_bytes`: on
// dense meshes the fill-in's exact discs are slow (docs/metrics.md).
void expect_catalogue_views(const test::TempDir& dir, const std::string& method,
                            std::uintmax_t max_bytes, int at_least) {
  const fs::path catalogue = test::catalogue_dir();
  if (catalogue.empty()) GTEST_SKIP() << test::kNoCatalogue;
  int meshes = 0, refused = 0;
  for (const fs::path& path : test::catalogue_meshes(catalogue)) {
    const std::string name = path.filename().string();
    SCOPED_TRACE(name);
#ifdef COVERPATH_TEST_SANITIZED
    // The sanitizers are slow, the fill-in's discs most.
    max_bytes = std::min<std::uintmax_t>(max_bytes, method.empty() ? 30'000 : 150'000);
    at_least = 0;
#endif
    if (fs::file_size(path) > max_bytes) continue;
    const fs::path out = dir / ("view-" + name);
    const CliRun r = run("-q view " + method + " " + path.string() + " -o " + out.string(), dir);
    if (r.code == exit_code(ErrorKind::kRefused)) {
      // A unit-less export read as metres and far coarser than the nozzle:
      // refused at once, naming the fix.
      EXPECT_NE(r.err.find("--units mm"), std::string::npos) << r.err;
      EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
      ++refused;
      continue;
    }
    ASSERT_EQ(r.code, 0) << r.err;
    const auto v = nlohmann::json::parse(test::read_text(out / "viewpoints.json"));
    const auto report = nlohmann::json::parse(test::read_text(out / "report.json"));
    const auto clusters = report["segment"]["num_clusters"].get<std::size_t>();
    EXPECT_EQ(v["viewpoints"].size(), clusters);
    EXPECT_EQ(report["view"]["clear"].get<std::size_t>() + report["view"]["corrected"].get<std::size_t>() +
                  report["view"]["occluded"].get<std::size_t>(),
              clusters);
    if (method.empty()) {
      EXPECT_TRUE(report["view"]["fill_in"].is_object());
    }
    ++meshes;
    fs::remove_all(out);
  }
  // Every mesh is viewed or refused; two thirds at least are viewed (34 of
  // 43 and 14 of 20 today).
  EXPECT_GE(meshes + refused, at_least);
  EXPECT_GE(3 * meshes, 2 * at_least);
  std::printf("[catalogue] %d meshes viewed, %d refused as unit-less and far coarser than the nozzle\n", meshes, refused);
}

// docs/metrics.md: --paper is the paper's method exactly. Its clusters are
// byte for byte those of `coverpath segment` (which this issue left alone),
// it adds no fill-in, and the default plan differs from it.
TEST_F(Cli, PaperIsTheSegmentStageExactly) {
  test::write_stl_binary(dir / "part.stl", test::make_icosphere(4, 30.0));  // a 6 cm ball in mm
  const std::string part = (dir / "part.stl").string();
  const CliRun seg = run("-q segment " + part + " -o " + (dir / "seg").string(), dir);
  ASSERT_EQ(seg.code, 0) << seg.err;
  const CliRun paper = run("-q view --paper " + part + " -o " + (dir / "paper").string(), dir);
  ASSERT_EQ(paper.code, 0) << paper.err;
  EXPECT_TRUE(test::read_text(dir / "seg" / "segmentation.json") == test::read_text(dir / "paper" / "segmentation.json"));
  const auto report = nlohmann::json::parse(test::read_text(dir / "paper" / "report.json"));
  EXPECT_TRUE(report["view"]["fill_in"].is_null());
  EXPECT_FALSE(report["metrics"].contains("fill_in_viewpoints"));
  EXPECT_LT(report["metrics"]["planned_or_unblowable_pct"].get<double>(), 99.5);
  const CliRun fill = run("-q view " + part + " -o " + (dir / "default").string(), dir);
  ASSERT_EQ(fill.code, 0) << fill.err;
  const auto filled = nlohmann::json::parse(test::read_text(dir / "default" / "report.json"));
  EXPECT_GE(filled["metrics"]["planned_or_unblowable_pct"].get<double>(), 99.5);
  EXPECT_GT(filled["segment"]["num_clusters"].get<int>(), report["segment"]["num_clusters"].get<int>());
  // --paper and a target together are refused.
  const CliRun both = run("-q view --paper --coverage-target 90 " + part + " -o " + (dir / "both").string(), dir);
  EXPECT_EQ(both.code, 2) << both.err;
}

// docs/view.md: every catalogue mesh runs through `coverpath view`.
TEST_F(Cli, EveryCatalogueMeshRunsThroughView) {
  expect_catalogue_views(dir, "--paper", std::numeric_limits<std::uintmax_t>::max(), 43);
}

// And the small ones with the default coverage target.
TEST_F(Cli, SmallCatalogueMeshesRunThroughViewWithFillIn) {
  expect_catalogue_views(dir, "", 150'000, 20);
}

TEST_F(Cli, BatchRecordsHaveTheDocumentedKeys) {
  fs::create_directories(dir / "plate");
  test::write_obj(dir / "plate" / "ball.obj", test::make_icosphere(3, 0.03));
  test::write_text(dir / "plate" / "broken.stl", "solid broken\n");
  const CliRun r = run("-q batch " + (dir / "plate").string() + " -o " + (dir / "out").string() +
                           " --part-memory-gb 0", dir);
  ASSERT_EQ(r.code, exit_code(ErrorKind::kPartsNotPlanned)) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(test::read_text(dir / "out" / "batch.json"));
  EXPECT_EQ(keys_of(summary), documented_keys("batch.json"));
  for (const auto& part : summary["parts"]) {
    EXPECT_EQ(keys_of(part), documented_keys("batch_part.json")) << part["name"];
    EXPECT_EQ(part, nlohmann::json::parse(test::read_text(dir / "out" / part["name"].get<std::string>() /
                                                          "batch_part.json")));
  }
}

}  // namespace
}  // namespace coverpath
