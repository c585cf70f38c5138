// coverpath batch: a whole build plate. Every part is planned by its own
// `coverpath plan` process, on this machine (-j workers) or as a Slurm job
// array; a killed batch resumes where it stopped (docs/batch.md).
#include "batch.h"
#include "cli.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/io/read_mesh.h"

#include <spdlog/spdlog.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <thread>

namespace coverpath::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string clock_text(double s) {
  if (!(s >= 0.0)) return "?";
  const long t = std::lround(s);
  char text[32];
  if (t >= 3600) {
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    std::snprintf(text, sizeof text, "%ld:%02ld", t / 60, t % 60);
  }
  return text;
}

// The batch's progress on stderr: a redrawn line on a terminal; otherwise a
// line per finished part.
class BatchProgress {
 public:
  explicit BatchProgress(const GlobalFlags& flags) : quiet_(flags.quiet), terminal_(::isatty(2) != 0) {}
  ~BatchProgress() {
    if (drawn_) std::fputc('\n', stderr);
  }
  void update(const batch::Progress& p, const json* finished) {
    if (quiet_) return;
    const std::string counts = std::to_string(p.counts.planned) + " planned, " +
                               std::to_string(p.counts.refused) + " refused, " + std::to_string(p.counts.failed) +
                               " failed";
    if (!terminal_) {
      if (finished == nullptr) return;
      std::fprintf(stderr, "coverpath: batch %zu/%zu: %s %s (%.1f s); %s; ETA %s\n", p.done, p.total,
                   finished->value("name", std::string()).c_str(), finished->value("status", std::string()).c_str(),
                   finished->value("planning_s", 0.0), counts.c_str(), clock_text(p.eta_s).c_str());
      return;
    }
    constexpr int kWidth = 24;
    const int filled = p.total == 0 ? kWidth : static_cast<int>(kWidth * p.done / p.total);
    std::string bar(static_cast<std::size_t>(filled), '=');
    bar.resize(kWidth, ' ');
    std::fprintf(stderr, "\r\033[Kbatch [%s] %zu/%zu  %s  %s, ETA %s", bar.c_str(), p.done, p.total,
                 counts.c_str(), clock_text(p.elapsed_s).c_str(),
                 p.done == p.total ? "0:00" : clock_text(p.eta_s).c_str());
    std::fflush(stderr);
    drawn_ = true;
  }

 private:
  bool quiet_, terminal_, drawn_ = false;
};

// "0-3,7,9-12" for sorted indices.
std::string index_ranges(const std::vector<std::size_t>& indices) {
  std::string out;
  for (std::size_t i = 0; i < indices.size();) {
    std::size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    if (!out.empty()) out += ",";
    out += std::to_string(indices[i]);
    if (j > i) out += "-" + std::to_string(indices[j]);
    i = j + 1;
  }
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Runs a command, returning its standard output; throws with its output when
// it fails.
std::string run_command(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen((command + " 2>&1").c_str(), "r"), ::pclose);
  if (!pipe) throw Error(ErrorKind::kInternal, "batch: cannot run " + command);
  std::string out;
  std::array<char, 4096> buffer{};
  while (std::size_t n = std::fread(buffer.data(), 1, buffer.size(), pipe.get())) out.append(buffer.data(), n);
  const int status = ::pclose(pipe.release());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw Error(ErrorKind::kInvalidOption, "batch --slurm: `" + command + "` failed: " + out);
  }
  return out;
}

bool on_path(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

int exit_for(const std::vector<json>& records) {
  return batch::count_statuses(records).all_planned() ? 0 : exit_code(ErrorKind::kPartsNotPlanned);
}

void print_summary(const GlobalFlags& flags, const fs::path& out, const std::vector<json>& records, double wall_s,
                   std::size_t skipped) {
  if (flags.quiet) return;
  const batch::StatusCounts c = batch::count_statuses(records);
  std::printf("coverpath batch: %zu parts: %d planned, %d refused, %d failed", records.size(), c.planned, c.refused,
              c.failed);
  if (skipped > 0) std::printf(" (%zu done before, not planned again)", skipped);
  if (wall_s >= 0.0) std::printf(", %s", clock_text(wall_s).c_str());
  std::printf("\n");
  for (const json& r : records) {
    const std::string s = r.value("status", std::string());
    if (s != "planned") {
      std::printf("  %s %s: %s\n", r.value("name", std::string()).c_str(), s.c_str(),
                  r.value("reason", std::string()).c_str());
    }
  }
  std::printf("summary: %s\n         %s\nindex: %s (open it in a browser)\n",
              fs::absolute(out / "batch.json").lexically_normal().c_str(),
              fs::absolute(out / "batch.csv").lexically_normal().c_str(),
              fs::absolute(out / "index.html").lexically_normal().c_str());
}

// OUT is new, empty, or a batch's folder; anything else is refused unless --force.
void prepare_batch_out(const fs::path& out, bool force) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    throw OutputError(ErrorKind::kOutputFailed, out.string() + ": exists and is not a folder; choose another -o");
  }
  if (fs::is_directory(out, ec) && !fs::is_empty(out, ec) && !fs::exists(out / "batch-manifest.json", ec) &&
      !force) {
    throw OutputError(ErrorKind::kOutputExists,
                      out.string() + ": not empty and not a batch's folder; choose another -o, or pass --force");
  }
  fs::create_directories(out, ec);
  if (ec) throw OutputError(ErrorKind::kOutputFailed, out.string() + ": cannot be created: " + ec.message());
}

// Holds OUT/.batch.lock for the rest of the process: a second batch into the
// same folder is refused while one runs (Slurm's tasks, each on its own
// part, take no lock).
void lock_batch_out(const fs::path& out) {
  const int fd = ::open((out / ".batch.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError(ErrorKind::kOutputFailed, (out / ".batch.lock").string() + ": cannot be created");
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    throw OutputError(ErrorKind::kOutputExists,
                      out.string() + ": another coverpath batch is writing into it; wait for it, or stop it first");
  }
  // The descriptor stays open, and the lock held, until the process ends.
}

// The records of every part for --collect: what OUT holds, or a failure for
// a part whose task left none.
std::vector<json> collect_records(const batch::Resolved& r) {
  batch::Settings settings = r.settings;
  settings.keep_failed = true;  // whatever a task recorded
  std::vector<json> records;
  for (std::size_t i = 0; i < r.parts.size(); ++i) {
    const batch::Part& part = r.parts[i];
    if (auto rec = batch::done_record(settings, part)) {
      records.push_back(std::move(*rec));
      continue;
    }
    json rec;
    rec["name"] = part.name;
    rec["input"] = part.path.string();
    rec["origin"] = part.origin;
    rec["copies"] = part.copies;
    rec["status"] = "failed";
    rec["reason"] = "no result: its Slurm task did not finish (see slurm/part-" + std::to_string(i) + ".out)";
    rec["metrics"] = nullptr;
    rec["report"] = nullptr;
    rec["thumbnail"] = nullptr;
    rec["log"] = "slurm/part-" + std::to_string(i) + ".out";
    rec["planning_s"] = nullptr;
    rec["peak_memory_mb"] = nullptr;
    records.push_back(std::move(rec));
  }
  return records;
}

// --collect, or --slurm-wait once the jobs are done: the summary of the batch
// prepared in `out` from what its tasks recorded, and the batch's exit code.
int collect_summary(const GlobalFlags& flags, const fs::path& out, std::size_t skipped) {
  const batch::Resolved r = batch::read_resolved_manifest(out);
  const std::vector<json> records = collect_records(r);
  batch::write_summary(r.settings.out, r.input, r.parts, records, -1.0, 0);
  print_summary(flags, r.settings.out, records, -1.0, skipped);
  return exit_for(records);
}

}  // namespace

Runner add_batch_command(CLI::App& app, const GlobalFlags& flags) {
  auto* command = app.add_subcommand(
      "batch", "Plan every part of a folder or manifest, each in its own process; resumes where a killed batch stopped");
  struct Args {
    std::string input, out, collect;
    int jobs = 0;
    int part_threads = 0;
    double timeout_s = 3600;
    double memory_gb = -1;
    bool keep_failed = false, no_thumbnails = false, force = false;
    bool slurm = false, slurm_wait = false, slurm_no_submit = false;
    int slurm_max_parallel = 0;
    std::string slurm_args;
    int task = -1;
    std::string units, cell, plan_options;
  };
  auto args = std::make_shared<Args>();
  command->add_option("INPUT", args->input, "A folder of meshes, or a manifest (.yaml, .csv: docs/batch.md)");
  command->add_option("-o,--out", args->out, "Output folder: one folder per part, batch.json, batch.csv, index.html");
  command->add_option("--units", args->units, "Every part's --units, unless the manifest gives its own")
      ->check(CLI::IsMember(unit_names()));
  command->add_option("--cell", args->cell, "Every part's --cell (robot cell YAML), unless the manifest gives its own")
      ->check(CLI::ExistingFile);
  command->add_option("--plan-options", args->plan_options,
                      "More plan arguments for every part, e.g. \"--coverage-target 99\", unless the manifest gives its own");
  command->add_option("-j,--jobs", args->jobs, "Parts planned at once (default: one per core)")
      ->check(CLI::PositiveNumber);
  command->add_option("--part-threads", args->part_threads,
                      "Threads per part (default: the cores divided among the jobs; 1 with --slurm)")
      ->check(CLI::PositiveNumber);
  command->add_option("--part-timeout-s", args->timeout_s, "Wall time a part may take before it is stopped")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_option("--part-memory-gb", args->memory_gb,
                      "Address space a part may use, in GB (default: 90 % of the memory divided among the jobs; 8 "
                      "with --slurm, also its --mem; 0: no limit)")
      ->check(CLI::NonNegativeNumber);
  command->add_flag("--keep-failed", args->keep_failed, "On resume, do not plan again the parts recorded as failed");
  command->add_flag("--no-thumbnails", args->no_thumbnails, "No thumbnail.png per part (index.html shows none)");
  command->add_flag("--force", args->force, "Write into a non-empty folder that is not a batch's");
  command->add_flag("--slurm", args->slurm,
                    "Submit the parts not yet done as a Slurm job array (sbatch), and a job that collects the summary");
  command->add_option("--slurm-max-parallel", args->slurm_max_parallel,
                      "With --slurm: at most this many parts run at once (the array's %M; default: no limit)")
      ->check(CLI::PositiveNumber);
  command->add_option("--slurm-args", args->slurm_args,
                      "With --slurm: more sbatch arguments, e.g. \"--partition=cpu --account=lab\"");
  command->add_flag("--slurm-wait", args->slurm_wait, "With --slurm: wait for the jobs, then collect the summary");
  command->add_flag("--slurm-no-submit", args->slurm_no_submit,
                    "With --slurm: write the job scripts into OUT/slurm but do not submit them");
  command->add_option("--collect", args->collect,
                      "Write the summary of a --slurm batch in this folder from what its tasks recorded");
  command->add_option("--task", args->task, "(Slurm array task) plan part I of the batch prepared in -o")
      ->group("")
      ->check(CLI::NonNegativeNumber);

  return [args, &flags]() -> int {
    set_stop_hook(&batch::kill_running_parts);
    const Clock::time_point start = Clock::now();

    if (!args->collect.empty()) return collect_summary(flags, args->collect, 0);
    if (args->out.empty()) throw Error(ErrorKind::kUsage, "batch: -o OUT is required");
    if (args->task >= 0) {  // one part of a prepared batch, as a Slurm array task runs it
      const batch::Resolved r = batch::read_resolved_manifest(args->out);
      if (static_cast<std::size_t>(args->task) >= r.parts.size()) {
        throw Error(ErrorKind::kUsage, "batch --task " + std::to_string(args->task) + ": the batch has " +
                                           std::to_string(r.parts.size()) + " parts");
      }
      const batch::Part& part = r.parts[static_cast<std::size_t>(args->task)];
      batch::Settings settings = r.settings;
      settings.jobs = 1;
      bool before = false;  // recorded by an earlier task: run_parts skips it
      const std::vector<json> records = batch::run_parts(
          settings, {part}, [&](const batch::Progress& p, const json*) { before = p.skipped > 0; });
      std::printf("coverpath batch: %s %s%s %s\n", part.name.c_str(), records[0].value("status", std::string()).c_str(),
                  before ? " before" : "", records[0].value("reason", std::string()).c_str());
      return 0;  // the record says how the part went
    }
    if (args->input.empty()) throw Error(ErrorKind::kUsage, "batch: INPUT (a folder of meshes or a manifest) is required");

    const batch::Defaults defaults{.units = args->units,
                                   .cell = args->cell,
                                   .options = batch::split_words(args->plan_options, "--plan-options")};
    const std::vector<batch::Part> parts = batch::read_input(args->input, defaults);
    const int cores = flags.threads > 0 ? flags.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    batch::Settings settings;
    settings.out = args->out;
    settings.jobs = args->jobs > 0 ? args->jobs : std::min<int>(cores, static_cast<int>(parts.size()));
    settings.threads_per_part =
        args->part_threads > 0 ? args->part_threads : args->slurm ? 1 : std::max(1, cores / settings.jobs);
    settings.part_timeout_s = args->timeout_s;
    if (args->memory_gb >= 0) {
      settings.part_memory_gb = args->memory_gb;
    } else {
      const double total_gb = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) *
                              static_cast<double>(::sysconf(_SC_PAGE_SIZE)) / (1024.0 * 1024.0 * 1024.0);
      // Here: the machine's memory shared by the jobs. On a cluster the nodes'
      // memory is not this machine's: ask for 8 GB a part unless told.
      settings.part_memory_gb = args->slurm ? 8.0 : std::floor(10.0 * 0.9 * total_gb / settings.jobs) / 10.0;
    }
    settings.keep_failed = args->keep_failed;
    settings.thumbnails = !args->no_thumbnails;
    if (settings.jobs * settings.threads_per_part > cores && !args->slurm) {
      spdlog::warn("batch: {} jobs x {} threads run more threads than the {} cores", settings.jobs,
                   settings.threads_per_part, cores);
    }
    prepare_batch_out(settings.out, args->force);
    lock_batch_out(settings.out);
    batch::write_resolved_manifest({.input = args->input, .settings = settings, .parts = parts});

    if (args->slurm) {
      if (!args->slurm_no_submit && !on_path("sbatch")) {
        throw Error(ErrorKind::kInvalidOption,
                    "batch --slurm: sbatch is not on PATH: run it on the cluster's login node (Debian: slurm-client), "
                    "or plan here without --slurm");
      }
      std::vector<std::size_t> todo;
      for (std::size_t i = 0; i < parts.size(); ++i) {
        if (!batch::done_record(settings, parts[i])) todo.push_back(i);
      }
      const fs::path slurm_dir = settings.out / "slurm";
      fs::create_directories(slurm_dir);
      const fs::path out_abs = fs::absolute(settings.out).lexically_normal();
      const std::string exe = shell_quote(batch::self_executable().string());
      const long minutes = std::lround(std::ceil((settings.part_timeout_s + 120.0) / 60.0));
      std::ostringstream parts_script;
      parts_script << "#!/bin/bash\n# coverpath batch --slurm: one array task per part not yet done (docs/batch.md).\n"
                   << "#SBATCH --job-name=coverpath-batch\n"
                   << "#SBATCH --array=" << index_ranges(todo)
                   << (args->slurm_max_parallel > 0 ? "%" + std::to_string(args->slurm_max_parallel) : "") << "\n"
                   << "#SBATCH --cpus-per-task=" << settings.threads_per_part << "\n"
                   << "#SBATCH --time=" << minutes << "\n"
                   << (settings.part_memory_gb > 0
                           ? "#SBATCH --mem=" + std::to_string(static_cast<long>(std::ceil(settings.part_memory_gb * 1024.0))) + "M\n"
                           : std::string())
                   << "#SBATCH --output=" << (out_abs / "slurm" / "part-%a.out").string() << "\n"
                   << "exec " << exe << " -q --threads " << settings.threads_per_part << " batch --task "
                   << "\"$SLURM_ARRAY_TASK_ID\" -o " << shell_quote(out_abs.string()) << "\n";
      std::ostringstream collect_script;
      collect_script << "#!/bin/bash\n# coverpath batch --slurm: the summary, once every part's task has ended.\n"
                     << "#SBATCH --job-name=coverpath-batch-collect\n#SBATCH --cpus-per-task=1\n#SBATCH --time=30\n"
                     << "#SBATCH --output=" << (out_abs / "slurm" / "collect.out").string() << "\n"
                     << "exec " << exe << " batch --collect " << shell_quote(out_abs.string()) << "\n";
      const fs::path parts_file = slurm_dir / "parts.sbatch", collect_file = slurm_dir / "collect.sbatch";
      write_file_atomic(parts_file, parts_script.str());
      write_file_atomic(collect_file, collect_script.str());
      fs::permissions(parts_file, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
      fs::permissions(collect_file, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
      if (args->slurm_no_submit) {
        std::printf("coverpath batch: %zu of %zu parts to plan; submit with\n  sbatch %s %s\nthen, when they are done,\n"
                    "  coverpath batch --collect %s\n",
                    todo.size(), parts.size(), args->slurm_args.c_str(), parts_file.c_str(), settings.out.c_str());
        return 0;
      }
      std::string collect_after;
      std::string array_id;
      if (!todo.empty()) {
        const std::string id = run_command("sbatch --parsable " + args->slurm_args + " " + shell_quote(parts_file.string()));
        array_id = id.substr(0, id.find_first_of(";\n"));
        collect_after = " --dependency=afterany:" + array_id;
      }
      const std::string cid =
          run_command("sbatch --parsable" + collect_after + " " + args->slurm_args + " " + shell_quote(collect_file.string()));
      const std::string collect_id = cid.substr(0, cid.find_first_of(";\n"));
      if (!flags.quiet) {
        std::printf("coverpath batch: %zu of %zu parts submitted as Slurm job %s, the summary as job %s\n", todo.size(),
                    parts.size(), array_id.empty() ? "(none: all done)" : array_id.c_str(), collect_id.c_str());
      }
      if (!args->slurm_wait) {
        if (!flags.quiet) {
          std::printf("when job %s ends: %s\n", collect_id.c_str(),
                      fs::absolute(settings.out / "index.html").lexically_normal().c_str());
        }
        return 0;
      }
      // Wait until neither job is queued or running, then summarise here.
      const std::string ids = array_id.empty() ? collect_id : array_id + "," + collect_id;
      while (!run_command("squeue -h -j " + ids + " -o %i").empty()) {
        std::this_thread::sleep_for(std::chrono::seconds(1));
      }
      return collect_summary(flags, settings.out, parts.size() - todo.size());
    }

    std::size_t skipped = 0;
    std::vector<json> records;
    {
      BatchProgress progress(flags);
      records = batch::run_parts(settings, parts, [&](const batch::Progress& p, const json* finished) {
        skipped = p.skipped;
        progress.update(p, finished);
      });
    }
    const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();
    batch::write_summary(settings.out, args->input, parts, records, wall_s, settings.jobs);
    print_summary(flags, settings.out, records, wall_s, skipped);
    return exit_for(records);
  };
}

}  // namespace coverpath::cli
