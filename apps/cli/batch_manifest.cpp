// What a batch holds: a folder of meshes, or a manifest in YAML or CSV, read
// into parts with absolute paths and checked `plan` arguments.
#include "batch.h"
#include "cli.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/read_mesh.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace coverpath::cli::batch {
namespace {

const std::set<std::string> kMeshExtensions{".stl", ".ply", ".obj", ".off", ".3mf"};
const std::set<std::string> kKeys{"path", "name", "units", "cell", "copies", "options"};
// Arguments the batch sets itself: a manifest gives them through its own keys.
const std::map<std::string, std::string> kReserved{
    {"-o", "the batch sets each part's output folder"},  {"--out", "the batch sets each part's output folder"},
    {"--force", "the batch sets each part's output folder"}, {"--units", "use the key `units`"},
    {"--cell", "use the key `cell`"},  {"-j", "the batch divides the cores (batch -j)"},
    {"--threads", "the batch divides the cores (batch -j)"}, {"-q", "the batch keeps each part's log"},
    {"--quiet", "the batch keeps each part's log"}, {"--thumbnail", "the batch asks for it"}};

[[noreturn]] void fail(const std::string& where, const std::string& problem) {
  throw Error(ErrorKind::kBadManifest, where + ": " + problem);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// What the batch itself writes into OUT: no part's folder may take these names.
const std::set<std::string> kBatchFiles{"slurm", "index.html", "batch.json", "batch.csv", "batch-manifest.json"};

bool valid_name(const std::string& name) {
  if (name.empty() || name.size() > 120 || name[0] == '.' || kBatchFiles.contains(name)) return false;
  return std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-' || c == '.';
  });
}

std::string folder_name(const std::string& stem) {
  std::string name;
  for (const unsigned char c : stem) name += (std::isalnum(c) || c == '-' || c == '.') ? static_cast<char>(c) : '_';
  if (name.empty() || name[0] == '.') name = "part" + name;
  name = name.substr(0, 120);
  if (kBatchFiles.contains(name)) name += "_part";  // a mesh called slurm.stl
  return name;
}

}  // namespace

std::vector<std::string> split_words(const std::string& text, const std::string& where) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (const char c : text) {
    if (quote != 0) {
      if (c == quote) {
        quote = 0;
      } else {
        word += c;
      }
    } else if (c == '\'' || c == '"') {
      quote = c;
      in_word = true;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (quote != 0) fail(where, "key `options`: a quote is not closed");
  if (in_word) words.push_back(word);
  return words;
}

namespace {

// One manifest entry, as text per key, before it is resolved.
struct Entry {
  std::map<std::string, std::string> values;
  std::vector<std::string> option_words;
  bool options_given = false;
  std::string where;                          // "file:line"
  std::map<std::string, std::string> key_at;  // key -> "file:line" of its value
};

Part resolve(const Entry& entry, const fs::path& base) {
  auto at = [&](const std::string& key) {
    const auto it = entry.key_at.find(key);
    return it == entry.key_at.end() ? entry.where : it->second;
  };
  auto value = [&](const std::string& key) {
    const auto it = entry.values.find(key);
    return it == entry.values.end() ? std::string() : it->second;
  };
  Part part;
  part.origin = entry.where;
  const std::string path = value("path");
  if (path.empty()) fail(entry.where, "key `path` is missing or empty: each part needs its mesh file");
  part.path = fs::absolute(base / path).lexically_normal();
  std::error_code ec;
  if (!fs::exists(part.path, ec)) fail(at("path"), "key `path`: " + part.path.string() + " does not exist");
  if (!fs::is_regular_file(part.path, ec)) fail(at("path"), "key `path`: " + part.path.string() + " is not a file");
  part.bytes = fs::file_size(part.path, ec);

  part.name = value("name");
  if (part.name.empty()) {
    part.name = folder_name(part.path.stem().string());
  } else if (!valid_name(part.name)) {
    fail(at("name"), "key `name`: '" + part.name +
                         "' is not a folder name: use letters, digits, '_', '-' and '.', not first, at most 120, and none "
                         "of the batch's own (slurm, index.html, batch.json, batch.csv, batch-manifest.json)");
  }
  part.units = value("units");
  if (!part.units.empty()) {
    const auto names = unit_names();
    if (std::find(names.begin(), names.end(), part.units) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      fail(at("units"), "key `units`: '" + part.units + "' is not one of " + list);
    }
  }
  if (const std::string cell = value("cell"); !cell.empty()) {
    part.cell = fs::absolute(base / cell).lexically_normal();
    if (!fs::is_regular_file(part.cell, ec)) fail(at("cell"), "key `cell`: " + part.cell.string() + " is not a file");
  }
  if (const std::string copies = value("copies"); !copies.empty()) {
    std::size_t used = 0;
    long n = 0;
    try {
      n = std::stol(copies, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != copies.size() || n < 1 || n > 100000) {
      fail(at("copies"), "key `copies`: '" + copies + "' is not a whole number from 1 to 100000");
    }
    part.copies = static_cast<int>(n);
  }
  part.options = entry.option_words;
  for (const std::string& word : part.options) {
    const std::string flag = word.substr(0, word.find('='));
    if (const auto it = kReserved.find(flag); it != kReserved.end()) {
      fail(at("options"), "key `options`: " + flag + " is not for a part's options: " + it->second);
    }
  }
  if (const std::string problem = check_plan_arguments(part); !problem.empty()) {
    fail(at("options"), "key `options`: " + problem);
  }
  return part;
}

std::string scalar_text(const YAML::Node& node, const std::string& where, const std::string& key) {
  if (!node.IsScalar()) fail(where, "key `" + key + "`: a single value is expected");
  return node.as<std::string>();
}

std::string yaml_where(const fs::path& file, const YAML::Node& node) {
  return file.string() + ":" + std::to_string(node.Mark().line + 1);
}

Entry yaml_entry(const fs::path& file, const YAML::Node& node, const Entry& defaults) {
  Entry entry = defaults;
  entry.where = yaml_where(file, node);
  if (node.IsScalar()) {  // a bare path
    entry.values["path"] = node.as<std::string>();
    entry.key_at["path"] = entry.where;
    return entry;
  }
  if (!node.IsMap()) fail(entry.where, "a part is a path or a map of " "path, name, units, cell, copies, options");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const std::string where = yaml_where(file, kv.first);
    if (!kKeys.contains(key)) {
      fail(where, "unknown key `" + key + "` (a part has path, name, units, cell, copies, options)");
    }
    entry.key_at[key] = where;
    if (key == "options") {
      entry.options_given = true;
      entry.option_words.clear();
      if (kv.second.IsSequence()) {
        for (const auto& w : kv.second) entry.option_words.push_back(scalar_text(w, where, key));
      } else if (!kv.second.IsNull()) {
        entry.option_words = split_words(scalar_text(kv.second, where, key), where);
      }
    } else {
      entry.values[key] = kv.second.IsNull() ? std::string() : scalar_text(kv.second, where, key);
    }
  }
  return entry;
}

// The command line's defaults as an entry.
Entry command_line_entry(const Defaults& d) {
  Entry e;
  const std::string where = "the command line";
  if (!d.units.empty()) e.values["units"] = d.units, e.key_at["units"] = where + " (--units)";
  if (!d.cell.empty()) e.values["cell"] = fs::absolute(d.cell).string(), e.key_at["cell"] = where + " (--cell)";
  if (!d.options.empty()) {
    e.option_words = d.options;
    e.options_given = true;
    e.key_at["options"] = where + " (--plan-options)";
  }
  return e;
}

std::vector<Entry> read_yaml(const fs::path& file, const Entry& base) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    throw Error(ErrorKind::kFileUnreadable, file.string() + ": cannot be opened");
  } catch (const YAML::Exception& e) {
    fail(file.string() + ":" + std::to_string(e.mark.line + 1), "not YAML: " + e.msg);
  }
  YAML::Node list = root;
  Entry defaults = base;
  if (root.IsMap()) {
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      if (key != "parts" && key != "defaults") {
        fail(yaml_where(file, kv.first), "unknown key `" + key + "` (a manifest has `parts` and `defaults`)");
      }
    }
    if (root["defaults"]) {
      if (!root["defaults"].IsMap()) fail(yaml_where(file, root["defaults"]), "key `defaults`: a map is expected");
      defaults = yaml_entry(file, root["defaults"], base);
      if (defaults.values.contains("path") || defaults.values.contains("name")) {
        fail(yaml_where(file, root["defaults"]), "key `defaults`: `path` and `name` belong to each part");
      }
      for (const auto& kv : root["defaults"]) defaults.key_at[kv.first.as<std::string>()] += " (defaults)";
    }
    list = root["parts"];
    if (!list) fail(file.string(), "key `parts` is missing: list the parts under it");
  }
  if (!list.IsSequence()) fail(yaml_where(file, list), "the parts are a list (`- path: part.stl`)");
  std::vector<Entry> entries;
  for (const auto& node : list) entries.push_back(yaml_entry(file, node, defaults));
  if (entries.empty()) fail(file.string(), "the manifest lists no parts");
  return entries;
}

// CSV (RFC 4180 quoting; '#' starts a comment line): a header names the
// columns, each a part's key; `path` is required.
std::vector<std::vector<std::string>> csv_rows(const fs::path& file, std::vector<int>& lines) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(ErrorKind::kFileUnreadable, file.string() + ": cannot be opened");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, field_started = false, row_started = false;
  int line = 1, row_line = 1;
  auto end_field = [&] {
    row.push_back(field);
    field.clear();
    field_started = false;
  };
  auto end_row = [&] {
    if (row_started) {
      end_field();
      const bool comment = !row.empty() && !row[0].empty() && row[0][0] == '#';
      const bool blank = row.size() == 1 && row[0].find_first_not_of(" \t\r") == std::string::npos;
      if (!comment && !blank) {
        rows.push_back(row);
        lines.push_back(row_line);
      }
    }
    row.clear();
    row_started = false;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (!row_started) {
      row_started = true;
      row_line = line;
    }
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        if (c == '\n') ++line;
        field += c;
      }
    } else if (c == '"' && !field_started) {
      quoted = field_started = true;
    } else if (c == ',') {
      end_field();
    } else if (c == '\n') {
      end_row();
      ++line;
    } else if (c != '\r') {
      field += c;
      field_started = true;
    }
  }
  if (quoted) fail(file.string() + ":" + std::to_string(row_line), "a quoted field is not closed");
  end_row();
  return rows;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::vector<Entry> read_csv(const fs::path& file, const Entry& base) {
  std::vector<int> lines;
  const auto rows = csv_rows(file, lines);
  if (rows.empty()) fail(file.string(), "the manifest is empty: a header line (path,units,...) and one line per part");
  const std::string header_at = file.string() + ":" + std::to_string(lines[0]);
  std::vector<std::string> columns;
  for (const std::string& raw : rows[0]) {
    const std::string key = lower(trim(raw));
    if (!kKeys.contains(key)) {
      fail(header_at, "unknown column `" + key + "` (columns: path, name, units, cell, copies, options)");
    }
    if (std::find(columns.begin(), columns.end(), key) != columns.end()) {
      fail(header_at, "column `" + key + "` is named twice");
    }
    columns.push_back(key);
  }
  if (std::find(columns.begin(), columns.end(), "path") == columns.end()) {
    fail(header_at, "no column `path`: the header's first line names the columns, `path` among them");
  }
  std::vector<Entry> entries;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    Entry entry = base;
    entry.where = file.string() + ":" + std::to_string(lines[r]);
    if (rows[r].size() != columns.size()) {
      fail(entry.where, std::to_string(rows[r].size()) + " fields where the header has " +
                            std::to_string(columns.size()) + " (quote a field that holds a comma)");
    }
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const std::string v = trim(rows[r][c]);
      if (v.empty() && columns[c] != "path") continue;  // an empty field: the default
      entry.key_at[columns[c]] = entry.where;
      if (columns[c] == "options") {
        entry.options_given = true;
        entry.option_words = split_words(v, entry.where);
      } else {
        entry.values[columns[c]] = v;
      }
    }
    entries.push_back(std::move(entry));
  }
  if (entries.empty()) fail(file.string(), "the manifest lists no parts, only its header");
  return entries;
}

}  // namespace

std::vector<Part> read_input(const fs::path& input, const Defaults& defaults) {
  const Entry base = command_line_entry(defaults);
  std::error_code ec;
  if (!fs::exists(input, ec)) {
    throw Error(ErrorKind::kFileNotFound, input.string() + ": does not exist; give a folder of meshes or a manifest");
  }
  std::vector<Part> parts;
  if (fs::is_directory(input, ec)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(input, ec)) {
      if (e.is_regular_file() && kMeshExtensions.contains(lower(e.path().extension().string()))) {
        files.push_back(e.path());
      }
    }
    if (ec) throw Error(ErrorKind::kFileUnreadable, input.string() + ": cannot be listed: " + ec.message());
    std::sort(files.begin(), files.end());
    if (files.empty()) {
      throw Error(ErrorKind::kBadManifest, input.string() + ": holds no mesh file (.stl .ply .obj .off .3mf)");
    }
    for (const fs::path& f : files) {
      Entry entry = base;
      entry.where = input.string();
      entry.values["path"] = fs::absolute(f).string();
      parts.push_back(resolve(entry, fs::path()));
      parts.back().name.clear();  // named below, with the clashes in view
    }
    // Names from the file names; the same stem twice keeps its extension too.
    std::map<std::string, int> stems;
    for (const Part& p : parts) ++stems[folder_name(p.path.stem().string())];
    std::set<std::string> taken;
    for (Part& p : parts) {
      std::string name = folder_name(p.path.stem().string());
      if (stems[name] > 1) name = folder_name(p.path.filename().string());
      std::string unique = name;
      for (int k = 2; taken.contains(unique); ++k) unique = name + "_" + std::to_string(k);
      taken.insert(unique);
      p.name = unique;
    }
    return parts;
  }
  const std::string ext = lower(input.extension().string());
  std::vector<Entry> entries;
  if (ext == ".yaml" || ext == ".yml") {
    entries = read_yaml(input, base);
  } else if (ext == ".csv") {
    entries = read_csv(input, base);
  } else {
    throw Error(ErrorKind::kBadManifest, input.string() +
                                             ": not a folder or a manifest (.yaml, .yml or .csv); to plan one mesh, "
                                             "use `coverpath plan`");
  }
  const fs::path folder = fs::absolute(input).parent_path();  // the manifest's paths are relative to it
  std::map<std::string, std::string> names;  // name -> where
  for (const Entry& e : entries) {
    Part part = resolve(e, folder);
    if (const auto it = names.find(part.name); it != names.end()) {
      fail(e.where, "the part name '" + part.name + "' is also that of the part at " + it->second +
                        ": give one of them a key `name`");
    }
    names[part.name] = e.where;
    parts.push_back(std::move(part));
  }
  return parts;
}

std::string check_plan_arguments(const Part& part) {
  CLI::App app;
  GlobalFlags flags;
  // The runner owns what the options are parsed into: it must outlive the parse.
  const Runner plan = add_plan_command(app, flags);
  std::vector<std::string> args{"plan", part.path.string(), "-o", "/nonexistent/coverpath-batch-check"};
  if (!part.units.empty()) args.insert(args.end(), {"--units", part.units});
  if (!part.cell.empty()) args.insert(args.end(), {"--cell", part.cell.string()});
  args.insert(args.end(), part.options.begin(), part.options.end());
  std::reverse(args.begin(), args.end());  // CLI11 takes them last first
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return {};
}

}  // namespace coverpath::cli::batch
