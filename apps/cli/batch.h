#pragma once
// coverpath batch: many parts, each planned by its own `coverpath plan`
// process (docs/batch.md). The pieces: what the batch holds (a folder of
// meshes or a manifest), running one part in isolation and recording it,
// and the summary (batch.json, batch.csv, index.html).

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace coverpath::cli::batch {

namespace fs = std::filesystem;

// One part of the batch, resolved: absolute paths, options checked.
struct Part {
  std::string name;                  // its folder under OUT: unique, [A-Za-z0-9._-]
  fs::path path;                     // the mesh, absolute
  std::string units;                 // --units; empty: plan's default (auto)
  fs::path cell;                     // --cell, absolute; empty: the default cell
  int copies = 1;                    // on the build plate (the plan is the same for each)
  std::vector<std::string> options;  // more `plan` arguments
  std::string origin;                // where it was listed: "manifest.yaml:12", or the folder
  std::uintmax_t bytes = 0;          // the mesh file's size (the biggest start first)
};

// What the command line gives every part (batch --units, --cell,
// --plan-options); a manifest's defaults and its parts' keys override it.
struct Defaults {
  std::string units;
  std::string cell;
  std::vector<std::string> options;
};

// The parts of INPUT: a folder (its mesh files, sorted by name, not
// recursive) or a manifest (.yaml/.yml or .csv). Throws Error (kBadManifest)
// naming the file, the line and the key; kFileNotFound for a missing INPUT.
std::vector<Part> read_input(const fs::path& input, const Defaults& defaults = {});

// Option text split as a shell would, without expansions (quotes group).
// Throws Error (kBadManifest) naming `where` for an unclosed quote.
std::vector<std::string> split_words(const std::string& text, const std::string& where);

// Checks a part's `plan` arguments the way `plan` parses them; returns the
// problem ("" when they parse).
std::string check_plan_arguments(const Part& part);

// What the batch was asked to do, besides its parts.
struct Settings {
  fs::path out;
  int jobs = 1;                  // parts planned at once
  int threads_per_part = 1;      // `plan --threads`
  double part_timeout_s = 3600;  // wall time per part
  double part_memory_gb = 0;     // address space per part (0: no limit)
  bool keep_failed = false;      // on resume, do not re-run parts recorded as failed
  bool thumbnails = true;
};

// This coverpath's own executable, which plans each part.
fs::path self_executable();

// The identity of a part's plan: the mesh's and cell file's bytes, the
// arguments and coverpath's version. Resume skips a part whose record has it.
// `mesh_sha256`: the mesh's checksum when the caller has it already.
std::string part_key(const Part& part, const std::string& mesh_sha256 = {});

// A file's bytes; empty when it cannot be read.
std::string read_file(const fs::path& path);

// How many records have each status.
struct StatusCounts {
  int planned = 0, refused = 0, failed = 0;
  void add(const nlohmann::json& record);
  bool all_planned() const { return refused == 0 && failed == 0; }
};
StatusCounts count_statuses(const std::vector<nlohmann::json>& records);

// A finished part, as OUT/<name>/batch_part.json records it.
struct Record {
  std::string name, status, reason;  // status: planned, refused, failed
  nlohmann::json json;               // the whole record
};

// The record of `part` in OUT, when it is there, whole, and of this key.
std::optional<nlohmann::json> done_record(const Settings& settings, const Part& part);

// A part whose plan is running in its own process group.
struct Running {
  Part part;
  int pid = -1;
  std::chrono::steady_clock::time_point start;
  // When SIGTERM was sent, the part having outlived its time limit.
  std::optional<std::chrono::steady_clock::time_point> terminated;
};

// Starts `coverpath plan` for the part (into OUT/.partial/<name>), with the
// memory limit set in the child. Throws Error on fork failure.
Running start_part(const Settings& settings, const Part& part);

// After its process ended (wait status, peak RSS in kB): the record, written
// into the part's folder, and the folder moved to OUT/<name> as a whole.
nlohmann::json finish_part(const Settings& settings, const Running& run, int wait_status, long max_rss_kb);

// Every part not yet done, `jobs` at a time, killing one that outlives its
// limit. `on_done` is called after each record, with how many are done;
// `stop_requested` is polled. Returns the records in the parts' order
// (skipped ones from OUT).
struct Progress {
  std::size_t total = 0, done = 0, skipped = 0;
  StatusCounts counts;
  double elapsed_s = 0, eta_s = -1;
};
std::vector<nlohmann::json> run_parts(const Settings& settings, const std::vector<Part>& parts,
                                      const std::function<void(const Progress&, const nlohmann::json*)>& on_update);

// Kills every running part's process group (the stop handler calls it).
void kill_running_parts();

// batch.json, batch.csv and index.html in OUT from the records.
void write_summary(const fs::path& out, const fs::path& input, const std::vector<Part>& parts,
                   const std::vector<nlohmann::json>& records, double wall_s, int jobs);

// The resolved parts and settings as OUT/batch-manifest.json (what Slurm
// tasks and --collect read), and back. Reading throws Error (kBadManifest)
// when the file is missing or not one of ours.
struct Resolved {
  fs::path input;
  Settings settings;
  std::vector<Part> parts;
};
void write_resolved_manifest(const Resolved& resolved);
Resolved read_resolved_manifest(const fs::path& out);

}  // namespace coverpath::cli::batch
