// coverpath batch against planning the parts one `coverpath plan` after
// another (today's way), on the shared catalogue: wall times, the speedup of
// -j 2 over -j 1, the batch's overhead per part, and a batch killed at a
// random moment and resumed against one that ran through.
//
//   bench_batch [--only N] [--skip-sequential]
// COVERPATH_TEST_MESHES names the catalogue; the coverpath binary is the one
// built beside this benchmark.
#include "bench_support.h"
#include "support/fixtures.h"

#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using coverpath::bench::Stopwatch;

const fs::path kCli = coverpath::test::cli_path();

int shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

json read_json(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

json without_timings(json summary) {
  summary.erase("run");
  summary.erase("input");
  for (json& p : summary["parts"]) {
    p.erase("planning_s");
    p.erase("peak_memory_mb");
  }
  return summary;
}

std::string counts(const fs::path& out) {
  const json c = read_json(out / "batch.json")["counts"];
  std::ostringstream s;
  s << c["planned"] << " planned, " << c["refused"] << " refused, " << c["failed"] << " failed";
  return s.str();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path meshes = coverpath::bench::mesh_dir_or_exit("bench_batch");
  std::size_t only = 0;
  bool sequential = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--only" && i + 1 < argc) only = std::stoul(argv[++i]);
    if (a == "--skip-sequential") sequential = false;
  }
  const fs::path work = fs::temp_directory_path() / ("bench_batch." + std::to_string(::getpid()));
  fs::create_directories(work / "plate");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(meshes)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".ply" || ext == ".stl" || ext == ".obj" || ext == ".off" || ext == ".3mf")) {
      files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  if (only > 0 && only < files.size()) files.resize(only);
  for (const fs::path& f : files) fs::create_symlink(f, work / "plate" / f.filename());
  const std::string plate = (work / "plate").string();
  std::printf("bench_batch: %zu meshes of %s, %u cores\n\n", files.size(), meshes.c_str(),
              std::thread::hardware_concurrency());

  // The overhead per part: a small part planned bare and as a batch of one.
  {
    const fs::path one = work / "one";
    fs::create_directories(one);
    coverpath::test::write_obj(one / "ball.obj", coverpath::test::make_icosphere(3, 0.03));  // 3 cm, 1,280 faces
    std::vector<double> bare, batch;
    for (int k = 0; k < 5; ++k) {
      Stopwatch a;
      shell(kCli.string() + " -q plan " + (one / "ball.obj").string() + " -o " + (work / "bare").string() +
            " --force --thumbnail > /dev/null 2>&1");
      bare.push_back(a.seconds());
      fs::remove_all(work / "single");
      Stopwatch b;
      shell(kCli.string() + " -q batch " + one.string() + " -o " + (work / "single").string() + " -j 1 > /dev/null 2>&1");
      batch.push_back(b.seconds());
    }
    std::printf("per-part overhead (a small part, median of 5): plan %.3f s, batch of one %.3f s: %.3f s more\n\n",
                median(bare), median(batch), median(batch) - median(bare));
  }

  // The tour's wall-time safety net (10 s) cuts the search on the biggest
  // parts when the machine is loaded, and then the plan depends on the load:
  // every run here lets the search's fixed work decide.
  const std::string plan_options = " --tour-time-s 600";
  std::printf("| how | wall | parts | sum of the parts' times | longest part | speedup |\n|---|---:|---|---:|---:|---:|\n");
  double sequential_s = 0.0;
  if (sequential) {  // today: one plan after another, each with every core
    Stopwatch s;
    int planned = 0;
    for (const fs::path& f : files) {
      const fs::path out = work / "sequential" / f.stem();
      planned += shell(kCli.string() + " -q plan " + f.string() + " -o " + out.string() + " --force" + plan_options +
                       " > /dev/null 2>&1") == 0;
    }
    sequential_s = s.seconds();
    std::printf("| `plan` per part, one after another | %.1f s | %d planned | | | 1.00 |\n", sequential_s, planned);
  }
  struct Config {
    const char* name;
    std::string args;
    double wall = 0.0;
  };
  std::vector<Config> configs{{"j1", " -j 1"}, {"j2", " -j 2"}, {"j1t1", " -j 1 --part-threads 1"}};
  for (Config& c : configs) {
    const fs::path out = work / c.name;
    Stopwatch s;
    shell(kCli.string() + " -q batch " + plate + " -o " + out.string() + c.args + " --plan-options '" + plan_options +
          "' > /dev/null 2>&1");
    c.wall = s.seconds();
    double sum = 0.0, longest = 0.0;
    std::string longest_name;
    const json summary = read_json(out / "batch.json");
    for (const json& p : summary["parts"]) {
      const double t = p["planning_s"].is_number() ? p["planning_s"].get<double>() : 0.0;
      sum += t;
      if (t > longest) longest = t, longest_name = p["name"].get<std::string>();
    }
    std::printf("| `batch%s` | %.1f s | %s | %.1f s | %.1f s (%s) | %.2f |\n", c.args.c_str(), c.wall,
                counts(out).c_str(), sum, longest, longest_name.c_str(),
                sequential_s > 0 ? sequential_s / c.wall : configs[0].wall / c.wall);
  }
  std::printf("\n-j 2 over -j 1 (both cores for each part): %.2f x; -j 2 over one part at a time on one core: %.2f x\n",
              configs[0].wall / configs[1].wall, configs[2].wall / configs[1].wall);

  // Killed at a random moment, then resumed: only what was not done is planned.
  std::mt19937 rng(std::random_device{}());
  const double kill_at = std::uniform_real_distribution<double>(0.1, 0.9)(rng) * configs[1].wall;
  const fs::path killed = work / "killed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string cli = kCli.string();
    ::execl("/bin/sh", "sh", "-c",
            (cli + " -q batch " + plate + " -o " + killed.string() + " -j 2 --plan-options '" + plan_options +
             "' > /dev/null 2>&1").c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(kill_at));
  ::kill(pid, SIGKILL);  // sh: the batch is its child; kill the whole group below
  shell("pkill -KILL -f 'batch " + plate + " -o " + killed.string() + "' > /dev/null 2>&1");
  ::waitpid(pid, nullptr, 0);
  std::size_t done_before = 0;
  for (const fs::path& f : files) done_before += fs::exists(killed / f.stem() / "batch_part.json");
  Stopwatch resume;
  shell(kCli.string() + " -q batch " + plate + " -o " + killed.string() + " -j 2 --plan-options '" + plan_options +
        "' > /dev/null 2>&1");
  const double resume_s = resume.seconds();
  const json resumed = without_timings(read_json(killed / "batch.json"));
  const json through = without_timings(read_json(work / "j2" / "batch.json"));
  const bool equal = resumed == through;
  for (std::size_t i = 0; !equal && i < resumed["parts"].size(); ++i) {
    if (resumed["parts"][i] != through["parts"][i]) {
      std::printf("  differs: %s: %s\n", resumed["parts"][i]["name"].get<std::string>().c_str(),
                  json::diff(through["parts"][i], resumed["parts"][i]).dump().c_str());
    }
  }
  std::printf("killed after %.1f s with %zu of %zu parts recorded; resumed in %.1f s; batch.json %s an uninterrupted "
              "run's, timings aside\n",
              kill_at, done_before, files.size(), resume_s, equal ? "equals" : "DIFFERS from");
  fs::remove_all(work);
  return equal ? 0 : 1;
}
