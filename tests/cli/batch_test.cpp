// coverpath batch as a user meets it: a folder or manifest of parts, each
// planned in its own process; failures isolated and recorded; a killed batch
// resumed without planning again what was done; the summary files.
#include "coverpath/core/exceptions.h"
#include "coverpath/report/thumbnail.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace coverpath {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The batch under the sanitizers reserves terabytes of address space, which
// an address-space limit refuses: those runs go without one.
#ifdef COVERPATH_TEST_SANITIZED
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
const std::string kNoLimit = " --part-memory-gb 0";

test::CliRun run(const std::string& args, const test::TempDir& dir, const std::string& env = "") {
  return test::run_cli(args, dir, env.empty() ? "" : env + " ");
}

json read_json(const fs::path& path) { return json::parse(test::read_text(path)); }

// Small parts that plan in about a second each: spheres of a few centimetres.
void write_parts(const fs::path& dir, int count) {
  fs::create_directories(dir);
  for (int i = 0; i < count; ++i) {
    test::write_obj(dir / ("sphere_" + std::to_string(i) + ".obj"), test::make_icosphere(3, 0.024 + 0.003 * i));
  }
}

// batch.json without what differs from run to run: the times, the memory and
// the run's own section.
json without_timings(json summary) {
  summary.erase("run");
  for (json& part : summary["parts"]) {
    part.erase("planning_s");
    part.erase("peak_memory_mb");
  }
  return summary;
}

const json& part_named(const json& summary, const std::string& name) {
  for (const json& p : summary["parts"]) {
    if (p["name"] == name) return p;
  }
  static const json none;
  ADD_FAILURE() << "no part " << name << " in batch.json";
  return none;
}

TEST(Batch, PlansAFolderAndWritesOneRowPerPartWithItsFiles) {
  test::TempDir dir;
  write_parts(dir / "plate", 2);
  test::write_text(dir / "plate" / "broken.stl", "solid x\n facet normal 0 0 1\n");
  test::write_text(dir / "plate" / "notes.txt", "not a mesh: left out");
  test::write_text(dir / "plate" / "index.html.stl", "solid x\n");  // its folder must not be the batch's page
  const test::CliRun r = run("-q batch " + (dir / "plate").string() + " -o " + (dir / "out").string() + " -j 2" + kNoLimit, dir);
  EXPECT_EQ(r.code, exit_code(ErrorKind::kPartsNotPlanned)) << r.err;

  const json summary = read_json(dir / "out" / "batch.json");
  ASSERT_EQ(summary["parts"].size(), 4u);  // the .txt is not a mesh
  EXPECT_EQ(summary["counts"]["planned"], 2);
  EXPECT_EQ(summary["counts"]["refused"], 2);
  EXPECT_EQ(part_named(summary, "index.html_part")["status"], "refused");
  EXPECT_EQ(summary["counts"]["failed"], 0);
  const json& broken = part_named(summary, "broken");
  EXPECT_EQ(broken["status"], "refused");
  EXPECT_NE(broken["reason"].get<std::string>().find("broken.stl"), std::string::npos) << broken["reason"];
  EXPECT_EQ(broken["exit_code"], exit_code(ErrorKind::kMalformedFile));
  for (const std::string name : {"sphere_0", "sphere_1"}) {
    const json& p = part_named(summary, name);
    EXPECT_EQ(p["status"], "planned");
    // Its folder holds a whole plan, and the row its figures.
    const json report = read_json(dir / "out" / name / "report.json");
    EXPECT_EQ(p["metrics"]["delivered_coverage_pct"], report["metrics"]["delivered_coverage_pct"]);
    EXPECT_EQ(p["metrics"]["viewpoints"], report["metrics"]["viewpoints"]);
    EXPECT_GT(p["metrics"]["kept_viewpoints"].get<int>(), 0);
    EXPECT_EQ(p["metrics"]["setups"], 1);
    EXPECT_GT(p["peak_memory_mb"].get<double>(), 1.0);
    for (const char* file : {"report.html", "trajectory.json", "toolpath.yaml", "thumbnail.png", "plan.log"}) {
      EXPECT_TRUE(fs::is_regular_file(dir / "out" / name / file)) << name << "/" << file;
    }
    EXPECT_FALSE(fs::exists(dir / "out" / name / "INCOMPLETE.txt"));
  }
  EXPECT_FALSE(fs::exists(dir / "out" / ".partial"));  // nothing half-done is left

  // batch.csv: a header and a line per part, in the same order.
  std::istringstream csv(test::read_text(dir / "out" / "batch.csv"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(csv, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0].rfind("name,status,reason,input,copies,coverage_pct", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("broken,refused,", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("index.html_part,refused,", 0), 0u) << lines[2];
  EXPECT_EQ(lines[3].rfind("sphere_0,planned,,", 0), 0u) << lines[3];

  // index.html links every report and inlines every thumbnail.
  const std::string index = test::read_text(dir / "out" / "index.html");
  EXPECT_NE(index.find("href=\"sphere_0/report.html\""), std::string::npos);
  EXPECT_NE(index.find("href=\"broken/plan.log\""), std::string::npos);
  std::size_t images = 0;
  for (std::size_t at = index.find("data:image/png;base64,"); at != std::string::npos;
       at = index.find("data:image/png;base64,", at + 1)) {
    ++images;
  }
  EXPECT_EQ(images, 2u);

  // Run again: everything is done, nothing is planned again.
  const test::CliRun again = run("batch " + (dir / "plate").string() + " -o " + (dir / "out").string() + kNoLimit, dir);
  EXPECT_EQ(again.code, exit_code(ErrorKind::kPartsNotPlanned)) << again.err;
  EXPECT_NE(again.out.find("4 done before"), std::string::npos) << again.out;
  EXPECT_EQ(without_timings(read_json(dir / "out" / "batch.json")), without_timings(summary));
}

TEST(Batch, ACrashAHangAnExhaustedMemoryAndABadFileAreRecordedAndTheRestIsPlanned) {
  test::TempDir dir;
  write_parts(dir / "plate", 4);
  test::write_text(dir / "plate" / "empty.ply", "");
  const std::string out = " -o " + (dir / "out").string();
  // The parts that end at once (a crash, a hang stopped after 2 s, an empty
  // file) under a short time limit; then the whole plate, with a limit no
  // loaded machine reaches, the failures kept and one part out of memory.
  test::write_text(dir / "quick.yaml", "- plate/sphere_0.obj\n- plate/sphere_1.obj\n- plate/empty.ply\n");
  const test::CliRun quick = run("-q batch " + (dir / "quick.yaml").string() + out + " -j 2 --part-timeout-s 2" +
                                     kNoLimit, dir, "COVERPATH_TEST_HOOK=crash=sphere_0.obj,hang=sphere_1.obj");
  EXPECT_EQ(quick.code, exit_code(ErrorKind::kPartsNotPlanned)) << quick.err;
  const std::string limit = kSanitized ? kNoLimit : " --part-memory-gb 1";
  const test::CliRun r = run("-q batch " + (dir / "plate").string() + out + " -j 2 --keep-failed" + limit, dir,
                             kSanitized ? "" : "COVERPATH_TEST_HOOK=oom=sphere_2.obj");
  EXPECT_EQ(r.code, exit_code(ErrorKind::kPartsNotPlanned)) << r.err;
  const json summary = read_json(dir / "out" / "batch.json");
  const json& crash = part_named(summary, "sphere_0");
  EXPECT_EQ(crash["status"], "failed");
  if (kSanitized) {  // ASan catches the SIGSEGV and reports it, then exits 1 or aborts (abort_on_error)
    EXPECT_TRUE(!crash["signal"].is_null() || crash["exit_code"] == 1) << crash;
  } else {
    EXPECT_EQ(crash["signal"], "SIGSEGV");
    EXPECT_NE(crash["reason"].get<std::string>().find("crashed"), std::string::npos) << crash["reason"];
  }
  const json& hang = part_named(summary, "sphere_1");
  EXPECT_EQ(hang["status"], "failed");
  EXPECT_NE(hang["reason"].get<std::string>().find("limit of 2 s"), std::string::npos) << hang["reason"];
  EXPECT_LT(hang["planning_s"].get<double>(), 2.0 + 6.0);  // stopped, then killed if need be
  if (!kSanitized) {
    const json& oom = part_named(summary, "sphere_2");
    EXPECT_EQ(oom["status"], "failed");
    EXPECT_NE(oom["reason"].get<std::string>().find("out of memory"), std::string::npos) << oom["reason"];
  }
  const json& empty = part_named(summary, "empty");
  EXPECT_EQ(empty["status"], "refused");
  EXPECT_EQ(empty["exit_code"], exit_code(ErrorKind::kEmptyMesh));
  EXPECT_EQ(part_named(summary, "sphere_3")["status"], "planned");
  if (kSanitized) EXPECT_EQ(part_named(summary, "sphere_2")["status"], "planned");
  EXPECT_EQ(summary["counts"]["failed"], kSanitized ? 2 : 3);

  // Without --keep-failed the failed parts are planned again (the hooks
  // gone: now they plan).
  const test::CliRun retry = run("-q batch " + (dir / "plate").string() + out + kNoLimit, dir);
  const json after = read_json(dir / "out" / "batch.json");
  EXPECT_EQ(after["counts"]["failed"], 0) << retry.err;
  EXPECT_EQ(after["counts"]["planned"], 4);
}

TEST(Batch, AKilledBatchResumesAndPlansOnlyThePartsNotYetDone) {
  test::TempDir dir;
  constexpr int kParts = 6;
  write_parts(dir / "plate", kParts);
  const std::string plate = (dir / "plate").string();

  // The whole batch once, uninterrupted.
  const test::CliRun whole = run("-q batch " + plate + " -o " + (dir / "whole").string() + " -j 2" + kNoLimit, dir);
  ASSERT_EQ(whole.code, 0) << whole.err;

  // Again, killed (SIGKILL: no chance to tidy up) at a random moment after the
  // first part is recorded and before the last.
  std::mt19937 rng(std::random_device{}());
  const fs::path out = dir / "killed";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string cli = test::cli_path().string();
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execl(cli.c_str(), cli.c_str(), "-q", "batch", plate.c_str(), "-o", out.c_str(), "-j", "2", "--part-memory-gb",
            "0", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  auto recorded = [&] {
    int n = 0;
    for (int i = 0; i < kParts; ++i) n += fs::exists(out / ("sphere_" + std::to_string(i)) / "batch_part.json");
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (recorded() < 1 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 1200)(rng)));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  const int before = recorded();
  ASSERT_GE(before, 1);
  if (before == kParts) GTEST_SKIP() << "the batch finished before it was killed";
  std::map<std::string, fs::file_time_type> stamps;
  for (int i = 0; i < kParts; ++i) {
    const fs::path record = out / ("sphere_" + std::to_string(i)) / "batch_part.json";
    if (fs::exists(record)) stamps[record.string()] = fs::last_write_time(record);
  }
  // Its parts die with it: nothing still writes into the folder.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(recorded(), before);

  const test::CliRun resumed = run("batch " + plate + " -o " + out.string() + " -j 2" + kNoLimit, dir);
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find(std::to_string(before) + " done before"), std::string::npos) << resumed.out;
  for (const auto& [record, stamp] : stamps) {
    EXPECT_EQ(fs::last_write_time(record), stamp) << record << " was planned again";
  }
  EXPECT_FALSE(fs::exists(out / ".partial"));
  json a = without_timings(read_json(dir / "whole" / "batch.json"));
  json b = without_timings(read_json(out / "batch.json"));
  EXPECT_EQ(a, b);
}

TEST(Batch, AManifestGivesEachPartItsUnitsCopiesAndOptions) {
  test::TempDir dir;
  // The same sphere in millimetres: without `units: mm` it would be a 60 m part.
  test::write_obj(dir / "mm_sphere.obj", test::make_icosphere(3, 30.0));
  test::write_obj(dir / "sphere.obj", test::make_icosphere(3, 0.03));
  auto manifest = [&](const std::string& options) {
    test::write_text(dir / "plate.yaml",
                     "defaults:\n  copies: 2\nparts:\n"
                     "  - path: mm_sphere.obj\n    units: mm\n    copies: 3\n"
                     "  - path: sphere.obj\n    name: low-target\n    options: " + options + "\n");
  };
  manifest("--coverage-target 90");
  const test::CliRun r = run("-q batch " + (dir / "plate.yaml").string() + " -o " + (dir / "out").string() + kNoLimit, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const json summary = read_json(dir / "out" / "batch.json");
  const json& mm = part_named(summary, "mm_sphere");
  EXPECT_EQ(mm["copies"], 3);
  EXPECT_EQ(read_json(dir / "out" / "mm_sphere" / "report.json")["input"]["units"], "mm");
  EXPECT_NEAR(mm["metrics"]["plate_execution_s"].get<double>(), 3.0 * mm["metrics"]["execution_s"].get<double>(),
              1e-9);
  const json& low = part_named(summary, "low-target");
  EXPECT_EQ(low["copies"], 2);
  EXPECT_EQ(read_json(dir / "out" / "low-target" / "report.json")["metrics"]["coverage_target_pct"], 90.0);
  EXPECT_EQ(summary["plate"]["copies"], 5);

  // A changed option plans that part again, and only that one.
  manifest("[--coverage-target, '95']");  // a list, this time
  const test::CliRun again = run("batch " + (dir / "plate.yaml").string() + " -o " + (dir / "out").string() + kNoLimit, dir);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("1 done before"), std::string::npos) << again.out;
  EXPECT_EQ(read_json(dir / "out" / "low-target" / "report.json")["metrics"]["coverage_target_pct"], 95.0);

  // The command line's options are every part's default; a part's own win.
  const test::CliRun defaults = run("-q batch " + (dir / "plate.yaml").string() + " -o " + (dir / "defaults").string() +
                                        " --plan-options '--coverage-target 80'" + kNoLimit, dir);
  ASSERT_EQ(defaults.code, 0) << defaults.err;
  EXPECT_EQ(read_json(dir / "defaults" / "mm_sphere" / "report.json")["metrics"]["coverage_target_pct"], 80.0);
  EXPECT_EQ(read_json(dir / "defaults" / "low-target" / "report.json")["metrics"]["coverage_target_pct"], 95.0);

  // The same as CSV.
  test::write_text(dir / "plate.csv",
                   "# the build plate\npath,units,copies,options\nmm_sphere.obj,mm,3,\n"
                   "sphere.obj,,1,\"--coverage-target 90 --seed 2\"\n");
  const test::CliRun csv = run("-q batch " + (dir / "plate.csv").string() + " -o " + (dir / "csv").string() + kNoLimit, dir);
  ASSERT_EQ(csv.code, 0) << csv.err;
  const json from_csv = read_json(dir / "csv" / "batch.json");
  EXPECT_EQ(part_named(from_csv, "sphere")["options"], json({"--coverage-target", "90", "--seed", "2"}));
  EXPECT_EQ(part_named(from_csv, "mm_sphere")["copies"], 3);
}

TEST(Batch, ManifestErrorsNameTheLineAndTheKey) {
  test::TempDir dir;
  test::write_obj(dir / "part.obj", test::make_icosphere(2, 0.03));
  struct Case {
    std::string file, text, expect;
  };
  const std::vector<Case> cases{
      {"a.yaml", "parts:\n  - path: part.obj\n    colour: red\n", "a.yaml:3: unknown key `colour`"},
      {"b.yaml", "parts:\n  - path: part.obj\n  - path: part.obj\n    copies: -2\n", "b.yaml:4: key `copies`"},
      {"c.yaml", "parts:\n  - path: missing.stl\n", "c.yaml:2: key `path`"},
      {"d.yaml", "parts:\n  - path: part.obj\n    units: furlongs\n", "d.yaml:3: key `units`"},
      {"e.yaml", "parts:\n  - path: part.obj\n    options: --no-such-option 3\n", "e.yaml:3: key `options`"},
      {"f.yaml", "parts:\n  - path: part.obj\n    options: --coverage-target 120\n", "f.yaml:3: key `options`"},
      {"g.yaml", "parts:\n  - path: part.obj\n    options: -o elsewhere\n", "g.yaml:3: key `options`: -o"},
      {"h.yaml", "parts:\n  - path: part.obj\n  - path: part.obj\n", "h.yaml:3: the part name 'part'"},
      {"i.yaml", "parts: [\n", "i.yaml:"},
      {"j.yaml", "parts:\n  - path: part.obj\n    name: ../escape\n", "j.yaml:3: key `name`"},
      {"j2.yaml", "parts:\n  - path: part.obj\n    name: slurm\n", "j2.yaml:3: key `name`"},
      {"k.csv", "path,copies\npart.obj,1\npart.obj,1,extra\n", "k.csv:3: 3 fields where the header has 2"},
      {"l.csv", "path,colour\npart.obj,red\n", "l.csv:1: unknown column `colour`"},
      {"m.csv", "units\nmm\n", "m.csv:1: no column `path`"},
      {"n.csv", "# a comment\npath,copies\npart.obj,many\n", "n.csv:3: key `copies`"},
  };
  for (const Case& c : cases) {
    test::write_text(dir / c.file, c.text);
    const test::CliRun r = run("batch " + (dir / c.file).string() + " -o " + (dir / ("out-" + c.file)).string(), dir);
    EXPECT_EQ(r.code, exit_code(ErrorKind::kBadManifest)) << c.file << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.file << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / ("out-" + c.file))) << c.file << ": a refused manifest writes nothing";
  }
  // A folder that is not a batch's is not written into.
  fs::create_directories(dir / "full");
  test::write_text(dir / "full" / "keep.txt", "mine");
  const test::CliRun full = run("batch " + (dir / "a.yaml").string() + " -o " + (dir / "full").string(), dir);
  EXPECT_NE(full.code, 0);
  test::write_text(dir / "ok.yaml", "- part.obj\n");
  const test::CliRun not_batch = run("batch " + (dir / "ok.yaml").string() + " -o " + (dir / "full").string(), dir);
  EXPECT_EQ(not_batch.code, exit_code(ErrorKind::kOutputExists)) << not_batch.err;
  EXPECT_EQ(test::read_text(dir / "full" / "keep.txt"), "mine");
}

// Inflates a PNG's IDAT (8-bit RGBA, filter 0 rows, as we write them).
std::vector<std::uint8_t> png_pixels(const std::string& png, int& width, int& height) {
  auto u32 = [&](std::size_t at) {
    return (static_cast<std::uint32_t>(static_cast<unsigned char>(png[at])) << 24) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(png[at + 1])) << 16) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(png[at + 2])) << 8) |
           static_cast<std::uint32_t>(static_cast<unsigned char>(png[at + 3]));
  };
  std::string idat;
  for (std::size_t at = 8; at + 8 <= png.size();) {
    const std::uint32_t length = u32(at);
    const std::string type = png.substr(at + 4, 4);
    if (type == "IHDR") {
      width = static_cast<int>(u32(at + 8));
      height = static_cast<int>(u32(at + 12));
    }
    if (type == "IDAT") idat += png.substr(at + 8, length);
    const auto crc = static_cast<std::uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(png.data() + at + 4), static_cast<uInt>(length + 4)));
    EXPECT_EQ(crc, u32(at + 8 + length)) << type << " chunk's CRC";
    at += 12 + length;
  }
  std::vector<std::uint8_t> rows(static_cast<std::size_t>(height) * (1 + 4 * width));
  uLongf size = rows.size();
  EXPECT_EQ(uncompress(rows.data(), &size, reinterpret_cast<const Bytef*>(idat.data()), idat.size()), Z_OK);
  EXPECT_EQ(size, rows.size());
  std::vector<std::uint8_t> rgba;
  for (int y = 0; y < height; ++y) {
    EXPECT_EQ(rows[static_cast<std::size_t>(y) * (1 + 4 * width)], 0);
    rgba.insert(rgba.end(), rows.begin() + y * (1 + 4 * width) + 1, rows.begin() + (y + 1) * (1 + 4 * width));
  }
  return rgba;
}

TEST(Thumbnail, DrawsThePartOpaqueOnATransparentGroundAndMarksInOrange) {
  const TriMesh cube = test::make_cube(0.1);
  int width = 0, height = 0;
  const std::string png = render_thumbnail_png(cube, {}, {.size_px = 64});
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const std::vector<std::uint8_t> plain = png_pixels(png, width, height);
  ASSERT_EQ(width, 64);
  ASSERT_EQ(height, 64);
  auto pixel = [&](const std::vector<std::uint8_t>& p, int x, int y) { return &p[(static_cast<std::size_t>(y) * 64 + x) * 4]; };
  EXPECT_EQ(pixel(plain, 32, 32)[3], 255);  // the part's middle
  EXPECT_EQ(pixel(plain, 0, 0)[3], 0);      // a corner: background
  EXPECT_EQ(pixel(plain, 63, 63)[3], 0);
  // The part fills the picture to its margin, no more: some column near each edge is drawn.
  int drawn = 0;
  for (int i = 0; i < 64 * 64; ++i) drawn += plain[static_cast<std::size_t>(i) * 4 + 3] > 0;
  EXPECT_GT(drawn, 64 * 64 / 3);
  EXPECT_LT(drawn, 64 * 64);
  // Every face marked: the middle turns orange (red above blue).
  const std::vector<std::uint8_t> all(static_cast<std::size_t>(cube.num_faces()), 1);
  const std::vector<std::uint8_t> marked = png_pixels(render_thumbnail_png(cube, all, {.size_px = 64}), width, height);
  EXPECT_GT(pixel(marked, 32, 32)[0], pixel(marked, 32, 32)[2]);
  EXPECT_LT(pixel(plain, 32, 32)[0], pixel(plain, 32, 32)[2]);
  // Wrong inputs are refused.
  EXPECT_THROW(render_thumbnail_png(cube, std::vector<std::uint8_t>(3, 1)), OptionError);
  EXPECT_THROW(render_thumbnail_png(cube, {}, {.size_px = 8}), OptionError);
  ThumbnailOptions sheared;
  sheared.rotation(0, 1) = 0.5;
  EXPECT_THROW(render_thumbnail_png(cube, {}, sheared), OptionError);
}

}  // namespace
}  // namespace coverpath
