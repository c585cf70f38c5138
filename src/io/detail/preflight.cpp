#include "preflight.h"

#include "coverpath/core/exceptions.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace coverpath::detail {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail(ErrorKind kind, const fs::path& path, const std::string& problem) {
  throw InputError(kind, path.string() + ": " + problem);
}

std::string read_prefix(const fs::path& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes(n, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(n));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return bytes;
}

std::string human_bytes(long double bytes) {
  std::ostringstream s;
  s.precision(3);
  if (bytes >= 1e9L) s << bytes / 1e9L << " GB";
  else if (bytes >= 1e6L) s << bytes / 1e6L << " MB";
  else s << static_cast<std::uint64_t>(bytes) << " bytes";
  return s.str();
}

// A header that claims more data than the file holds: a plainly cut file is
// "truncated"; a claim far beyond the file (a corrupt or hostile count) is a
// size-limit error, so neither ever reaches an allocation.
[[noreturn]] void fail_claim(const fs::path& path, const std::string& what, long double needed,
                             std::uintmax_t have) {
  const bool absurd = needed > 2.0L * static_cast<long double>(have) + 1024.0L;
  fail(absurd ? ErrorKind::kSizeLimit : ErrorKind::kMalformedFile, path,
       "header claims " + what + " (at least " + human_bytes(needed) + ") but the file has only " +
           human_bytes(static_cast<long double>(have)) +
           (absurd ? "; the count is corrupt" : "; the file is truncated, export it again"));
}

bool looks_binary(const std::string& bytes) {
  return std::any_of(bytes.begin(), bytes.end(), [](char c) { return c == '\0'; });
}

std::size_t ply_scalar_size(const std::string& type) {
  static const std::map<std::string, std::size_t> sizes = {
      {"char", 1},   {"uchar", 1},  {"int8", 1},   {"uint8", 1},  {"short", 2},   {"ushort", 2},
      {"int16", 2},  {"uint16", 2}, {"int", 4},    {"uint", 4},   {"int32", 4},   {"uint32", 4},
      {"float", 4},  {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = sizes.find(type);
  return it == sizes.end() ? 0 : it->second;
}

}  // namespace

bool preflight_stl(const fs::path& path, std::uintmax_t file_bytes) {
  const std::string head = read_prefix(path, 84);
  if (file_bytes >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, head.data() + 80, 4);
    const std::uintmax_t binary_size = 84 + 50 * static_cast<std::uintmax_t>(n);
    if (binary_size == file_bytes) return true;
  }
  std::size_t start = head.find_first_not_of(" \t\r\n");
  const bool ascii = start != std::string::npos && head.compare(start, 5, "solid") == 0 && !looks_binary(head);
  if (ascii) return false;
  if (file_bytes < 84) {
    fail(ErrorKind::kMalformedFile, path,
         "is " + std::to_string(file_bytes) + " bytes: too short for a binary STL and not ASCII STL");
  }
  std::uint32_t n = 0;
  std::memcpy(&n, head.data() + 80, 4);
  const long double needed = 84.0L + 50.0L * n;
  if (needed > static_cast<long double>(file_bytes)) {
    fail_claim(path, std::to_string(n) + " triangles", needed, file_bytes);
  }
  // Longer than the header says: trailing bytes after the triangles. Most
  // exporters never do this; accept the triangles the header counts.
  return true;
}

void preflight_ply(const fs::path& path, std::uintmax_t file_bytes) {
  const std::string head = read_prefix(path, 1 << 16);
  if (head.rfind("ply", 0) != 0) {
    fail(ErrorKind::kMalformedFile, path, "does not start with 'ply': not a PLY file");
  }
  const std::size_t end = head.find("end_header");
  if (end == std::string::npos) {
    fail(ErrorKind::kMalformedFile, path, "has no 'end_header' in its first 64 KiB: not a valid PLY header");
  }
  std::istringstream lines(head.substr(0, end));
  std::string line, format;
  struct Element {
    std::string name;
    long double count = 0;
    std::size_t min_bytes = 0;  // binary: fixed scalars + list counts
    std::size_t properties = 0;
  };
  std::vector<Element> elements;
  bool has_face = false;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "format") {
      words >> format;
    } else if (keyword == "element") {
      Element e;
      std::string count;
      words >> e.name >> count;
      try {
        std::size_t used = 0;
        e.count = std::stold(count, &used);
        if (used != count.size() || e.count < 0) throw std::invalid_argument(count);
      } catch (const std::exception&) {
        fail(ErrorKind::kMalformedFile, path, "PLY element '" + e.name + "' has an invalid count '" + count + "'");
      }
      has_face = has_face || e.name == "face" || e.name == "faces";
      elements.push_back(e);
    } else if (keyword == "property" && !elements.empty()) {
      std::string type;
      words >> type;
      ++elements.back().properties;
      if (type == "list") {
        std::string count_type;
        words >> count_type;
        elements.back().min_bytes += ply_scalar_size(count_type);
      } else {
        elements.back().min_bytes += ply_scalar_size(type);
      }
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
    fail(ErrorKind::kMalformedFile, path, "PLY format '" + format + "' is not ascii or binary");
  }
  if (!has_face) {
    fail(ErrorKind::kEmptyMesh, path, "PLY header declares no 'face' element: a point cloud, not a mesh");
  }
  long double needed = 0;
  std::string what;
  for (const Element& e : elements) {
    if (e.count > std::numeric_limits<std::int32_t>::max()) {
      fail(ErrorKind::kSizeLimit, path,
           "PLY header declares " + std::to_string(static_cast<unsigned long long>(e.count)) + " " + e.name +
               " elements, beyond coverpath's 2^31 limit");
    }
    // ASCII items take at least two characters per property ("0 ").
    const std::size_t per_item = format == "ascii" ? 2 * std::max<std::size_t>(e.properties, 1) : e.min_bytes;
    needed += e.count * static_cast<long double>(per_item);
    what += (what.empty() ? "" : " and ") + std::to_string(static_cast<unsigned long long>(e.count)) + " " + e.name +
            " elements";
  }
  if (needed > static_cast<long double>(file_bytes)) fail_claim(path, what, needed, file_bytes);
}

void preflight_off(const fs::path& path, std::uintmax_t file_bytes) {
  const std::string head = read_prefix(path, 4096);
  std::istringstream words(head);
  std::string magic;
  words >> magic;
  if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0) {
    fail(ErrorKind::kMalformedFile, path, "does not start with 'OFF': not an OFF file");
  }
  // Skip comment lines between the magic and the counts.
  std::string token;
  long double counts[2] = {-1, -1};
  int got = 0;
  while (got < 2 && words >> token) {
    if (token[0] == '#') {
      std::getline(words, token);
      continue;
    }
    if (token == "BINARY") continue;
    try {
      std::size_t used = 0;
      counts[got] = std::stold(token, &used);
      if (used != token.size() || counts[got] < 0) throw std::invalid_argument(token);
      ++got;
    } catch (const std::exception&) {
      fail(ErrorKind::kMalformedFile, path, "OFF header has an invalid count '" + token + "'");
    }
  }
  if (got < 2) fail(ErrorKind::kMalformedFile, path, "OFF header lacks the vertex and face counts");
  if (counts[0] > std::numeric_limits<std::int32_t>::max() || counts[1] > std::numeric_limits<std::int32_t>::max()) {
    fail(ErrorKind::kSizeLimit, path, "OFF header declares more than 2^31 vertices or faces");
  }
  if (counts[1] == 0) fail(ErrorKind::kEmptyMesh, path, "OFF header declares 0 faces");
  // Text: a vertex takes at least "0 0 0\n", a face at least "3 0 1 2\n"; binary more.
  const long double needed = 6.0L * counts[0] + 8.0L * counts[1];
  if (needed > static_cast<long double>(file_bytes)) {
    fail_claim(path,
               std::to_string(static_cast<unsigned long long>(counts[0])) + " vertices and " +
                   std::to_string(static_cast<unsigned long long>(counts[1])) + " faces",
               needed, file_bytes);
  }
}

void preflight_text(const fs::path& path) {
  if (looks_binary(read_prefix(path, 4096))) {
    fail(ErrorKind::kMalformedFile, path, "contains binary data: not a text OBJ file");
  }
}

}  // namespace coverpath::detail
