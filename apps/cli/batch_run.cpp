// Running a batch's parts: each in its own `coverpath plan` process, in its
// own process group, under a time and an address-space limit; recorded only
// once its folder is whole (OUT/.partial/<name> is renamed to OUT/<name>).
#include "batch.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/version.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace coverpath::cli::batch {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr const char* kRecordFile = "batch_part.json";
constexpr const char* kLogFile = "plan.log";
constexpr double kTermGraceS = 5.0;  // after SIGTERM, SIGKILL

std::mutex running_mutex;
std::set<int> running_groups;  // process groups of parts being planned

const char* signal_name(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGABRT: return "SIGABRT";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGKILL: return "SIGKILL";
    case SIGTERM: return "SIGTERM";
    case SIGINT: return "SIGINT";
    case SIGXCPU: return "SIGXCPU";
    default: return nullptr;
  }
}

// The part's error line from its log ("coverpath: error: ..."), without the prefix.
std::string error_line(const fs::path& log) {
  std::istringstream in(read_file(log));
  std::string found;
  for (std::string line; std::getline(in, line);) {
    for (const char* prefix : {"coverpath: error: ", "coverpath: internal error: "}) {
      if (line.rfind(prefix, 0) == 0) found = line.substr(std::strlen(prefix));
    }
  }
  return found;
}

std::string seconds_text(double s) {
  std::ostringstream out;
  out << s;
  return out.str();
}

// What report.json says that a list of parts shows.
json summary_metrics(const json& report, int copies) {
  json m = json::object();
  const json& metrics = report.value("metrics", json::object());
  for (const char* key : {"coverage_pct", "planned_coverage_pct", "delivered_coverage_pct", "unblowable_pct",
                          "viewpoints", "execution_s"}) {
    m[key] = metrics.contains(key) ? metrics[key] : json(nullptr);
  }
  const json& robot = report.value("robot", json::object());
  m["kept_viewpoints"] = robot.contains("kept_viewpoints") ? robot["kept_viewpoints"] : json(nullptr);
  m["setups"] = robot.contains("setups") ? json(robot["setups"].size()) : json(robot.is_object() && !robot.empty() ? 1 : 0);
  m["plate_execution_s"] = m["execution_s"].is_number() ? json(m["execution_s"].get<double>() * copies) : json(nullptr);
  return m;
}

}  // namespace

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void StatusCounts::add(const json& record) {
  const std::string s = record.value("status", std::string());
  planned += s == "planned";
  refused += s == "refused";
  failed += s == "failed";
}

StatusCounts count_statuses(const std::vector<json>& records) {
  StatusCounts c;
  for (const json& r : records) c.add(r);
  return c;
}

fs::path self_executable() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error(ErrorKind::kInternal, "batch: cannot find its own executable (/proc/self/exe): " + ec.message());
  return exe;
}

std::string part_key(const Part& part, const std::string& mesh_sha256) {
  std::ostringstream text;
  text << "coverpath " << kVersion << "\nmesh " << (mesh_sha256.empty() ? sha256_file(part.path) : mesh_sha256)
       << "\nunits " << part.units << "\ncell "
       << (part.cell.empty() ? std::string("default") : sha256_file(part.cell)) << "\ncopies " << part.copies;
  for (const std::string& o : part.options) text << "\noption " << o;
  return sha256_hex(text.str());
}

std::optional<json> done_record(const Settings& settings, const Part& part) {
  const fs::path file = settings.out / part.name / kRecordFile;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return std::nullopt;
  const json record = json::parse(read_file(file), nullptr, false);
  if (record.is_discarded() || !record.is_object()) return std::nullopt;
  if (record.value("key", std::string()) != part_key(part)) return std::nullopt;  // another input or options
  const std::string status = record.value("status", std::string());
  if (status == "planned" || status == "refused" || (status == "failed" && settings.keep_failed)) return record;
  return std::nullopt;
}

Running start_part(const Settings& settings, const Part& part) {
  const fs::path work = settings.out / ".partial" / part.name;
  std::error_code ec;
  fs::remove_all(work, ec);
  fs::create_directories(work, ec);
  if (ec) throw OutputError(ErrorKind::kOutputFailed, work.string() + ": cannot be created: " + ec.message());

  std::vector<std::string> args{self_executable().string(), "--threads", std::to_string(settings.threads_per_part),
                                "plan", part.path.string(), "-o", work.string(), "--force"};
  if (settings.thumbnails) args.emplace_back("--thumbnail");
  if (!part.units.empty()) args.insert(args.end(), {"--units", part.units});
  if (!part.cell.empty()) args.insert(args.end(), {"--cell", part.cell.string()});
  args.insert(args.end(), part.options.begin(), part.options.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  const int log = ::open((work / kLogFile).c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int null = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (log < 0 || null < 0) {
    if (log >= 0) ::close(log);
    if (null >= 0) ::close(null);
    throw OutputError(ErrorKind::kOutputFailed, (work / kLogFile).string() + ": cannot be written");
  }
  rlimit memory{RLIM_INFINITY, RLIM_INFINITY};
  if (settings.part_memory_gb > 0) {
    memory.rlim_cur = memory.rlim_max = static_cast<rlim_t>(settings.part_memory_gb * 1024.0 * 1024.0 * 1024.0);
  }

  const std::lock_guard<std::mutex> lock(running_mutex);  // a stop sees the group as soon as it exists
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(log);
    ::close(null);
    throw Error(ErrorKind::kInternal, std::string("batch: cannot start a process: ") + std::strerror(errno));
  }
  if (pid == 0) {  // the child: only async-signal-safe calls until exec
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // a batch killed outright takes its parts with it
    if (::getppid() != parent) ::_exit(127);  // it died before the line above
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);  // the batch blocks SIGINT and SIGTERM; plan handles its own
    if (settings.part_memory_gb > 0) ::setrlimit(RLIMIT_AS, &memory);
    ::dup2(null, 0);
    ::dup2(log, 1);
    ::dup2(log, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here: either side may run first
  ::close(log);
  ::close(null);
  running_groups.insert(pid);
  return Running{.part = part, .pid = pid, .start = Clock::now(), .terminated = std::nullopt};
}

json finish_part(const Settings& settings, const Running& run, int wait_status, long max_rss_kb) {
  {
    const std::lock_guard<std::mutex> lock(running_mutex);
    running_groups.erase(run.pid);
  }
  ::kill(-run.pid, SIGKILL);  // anything the part left behind in its group
  const Part& part = run.part;
  const fs::path work = settings.out / ".partial" / part.name;
  const double seconds = std::chrono::duration<double>(Clock::now() - run.start).count();

  json record;
  record["name"] = part.name;
  record["input"] = part.path.string();
  record["origin"] = part.origin;
  const std::string mesh_sha256 = sha256_file(part.path);
  record["sha256"] = mesh_sha256;
  record["units"] = part.units.empty() ? json(nullptr) : json(part.units);
  record["cell"] = part.cell.empty() ? json(nullptr) : json(part.cell.string());
  record["copies"] = part.copies;
  record["options"] = part.options;
  record["key"] = part_key(part, mesh_sha256);
  record["coverpath"] = kVersion;

  const std::string reason_line = error_line(work / kLogFile);
  const bool timed_out = run.terminated.has_value();
  const std::string timeout_reason =
      "took longer than its limit of " + seconds_text(settings.part_timeout_s) + " s (--part-timeout-s)";
  std::string status = "failed", reason;
  json exit_code = nullptr, signal = nullptr;
  if (WIFEXITED(wait_status)) {
    const int code = WEXITSTATUS(wait_status);
    exit_code = code;
    const bool out_of_memory = reason_line.find("out of memory") != std::string::npos;
    if (timed_out) {
      reason = timeout_reason;
    } else if (code == 0) {
      status = "planned";
    } else if (out_of_memory && settings.part_memory_gb > 0) {
      reason = "ran out of memory under its limit of " + seconds_text(settings.part_memory_gb) +
               " GB (--part-memory-gb)";
    } else if ((code >= 10 && code <= 17) || code == 22 || code == 23 || code == 24) {
      status = "refused";
      reason = reason_line.empty() ? "refused with exit code " + std::to_string(code) : reason_line;
    } else if (code == 127) {
      reason = "could not start " + self_executable().string();
    } else if (code == 130 || code == 143) {
      reason = std::string("stopped from outside by ") + (code == 130 ? "SIGINT" : "SIGTERM");
    } else {
      reason = reason_line.empty() ? "exit code " + std::to_string(code) + " (its plan.log says more)" : reason_line;
    }
  } else if (WIFSIGNALED(wait_status)) {
    const int sig = WTERMSIG(wait_status);
    const char* name = signal_name(sig);
    signal = name ? std::string(name) : "signal " + std::to_string(sig);
    if (timed_out) {
      reason = timeout_reason + ", killed";
    } else if (sig == SIGKILL) {
      reason = "killed by SIGKILL (the kernel's out-of-memory killer, or a kill from outside)";
    } else {
      reason = "crashed: killed by " + signal.get<std::string>() + "; please report it with the input file";
    }
  }
  record["status"] = status;
  record["reason"] = reason;
  record["exit_code"] = exit_code;
  record["signal"] = signal;

  std::error_code ec;
  const bool have_report = status == "planned" && fs::is_regular_file(work / "report.json", ec);
  if (status == "planned" && !have_report) {  // exit 0 without a report: not a whole plan
    record["status"] = status = "failed";
    record["reason"] = reason = "finished without writing report.json";
  }
  if (have_report) {
    const json report = json::parse(read_file(work / "report.json"), nullptr, false);
    record["metrics"] = report.is_discarded() ? json(nullptr) : summary_metrics(report, part.copies);
  } else {
    record["metrics"] = nullptr;
  }
  record["report"] = have_report ? json(part.name + "/report.html") : json(nullptr);
  record["thumbnail"] = fs::is_regular_file(work / "thumbnail.png", ec) ? json(part.name + "/thumbnail.png")
                                                                        : json(nullptr);
  record["log"] = part.name + "/" + kLogFile;
  record["planning_s"] = seconds;
  record["peak_memory_mb"] = static_cast<double>(max_rss_kb) / 1024.0;

  // The record goes in last; then the folder replaces any earlier one whole.
  write_file_atomic(work / kRecordFile, record.dump(1) + "\n");
  const fs::path final_dir = settings.out / part.name;
  fs::remove_all(final_dir, ec);
  fs::rename(work, final_dir, ec);
  if (ec) throw OutputError(ErrorKind::kOutputFailed, final_dir.string() + ": cannot be written: " + ec.message());
  return record;
}

void kill_running_parts() {
  const std::lock_guard<std::mutex> lock(running_mutex);
  for (const int group : running_groups) ::kill(-group, SIGTERM);
}

std::vector<json> run_parts(const Settings& settings, const std::vector<Part>& parts,
                            const std::function<void(const Progress&, const json*)>& on_update) {
  std::vector<json> records(parts.size());
  Progress progress;
  progress.total = parts.size();
  auto count = [&](const json& r) {
    progress.counts.add(r);
    ++progress.done;
  };
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (auto r = done_record(settings, parts[i])) {
      records[i] = std::move(*r);
      count(records[i]);
      ++progress.skipped;
    } else {
      todo.push_back(i);
    }
  }
  // The biggest first, so that no long part starts last and runs alone.
  std::stable_sort(todo.begin(), todo.end(), [&](std::size_t a, std::size_t b) { return parts[a].bytes > parts[b].bytes; });
  const Clock::time_point start = Clock::now();
  std::size_t next = 0, finished_here = 0;
  std::map<int, std::pair<std::size_t, Running>> active;  // pid -> (part index, run)
  on_update(progress, nullptr);
  auto last_update = Clock::now();
  while (next < todo.size() || !active.empty()) {
    while (active.size() < static_cast<std::size_t>(std::max(1, settings.jobs)) && next < todo.size()) {
      const std::size_t i = todo[next++];
      Running run = start_part(settings, parts[i]);
      active.emplace(run.pid, std::make_pair(i, std::move(run)));
    }
    int status = 0;
    rusage usage{};
    const pid_t pid = ::wait4(-1, &status, WNOHANG, &usage);
    const Clock::time_point now = Clock::now();
    progress.elapsed_s = std::chrono::duration<double>(now - start).count();
    if (pid > 0) {
      const auto it = active.find(pid);
      if (it == active.end()) continue;  // not ours
      const std::size_t i = it->second.first;
      records[i] = finish_part(settings, it->second.second, status, usage.ru_maxrss);
      active.erase(it);
      count(records[i]);
      ++finished_here;
      const std::size_t left = todo.size() - finished_here;
      progress.eta_s = progress.elapsed_s / static_cast<double>(finished_here) * static_cast<double>(left);
      on_update(progress, &records[i]);
      last_update = now;
      continue;
    }
    for (auto& [child, entry] : active) {
      Running& run = entry.second;
      const double age = std::chrono::duration<double>(now - run.start).count();
      if (!run.terminated && age > settings.part_timeout_s) {
        run.terminated = now;
        ::kill(-child, SIGTERM);
      } else if (run.terminated && std::chrono::duration<double>(now - *run.terminated).count() > kTermGraceS) {
        ::kill(-child, SIGKILL);
      }
    }
    if (now - last_update > std::chrono::seconds(1)) {
      on_update(progress, nullptr);
      last_update = now;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::error_code ec;
  fs::remove(settings.out / ".partial", ec);  // only when empty
  return records;
}

}  // namespace coverpath::cli::batch
