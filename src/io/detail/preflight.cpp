#include "preflight.h"

#include "coverpath/core/exceptions.h"

#include <minizip/unzip.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace coverpath::detail {
namespace fs = std::filesystem;

namespace {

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

}  // namespace

[[noreturn]] void fail(ErrorKind kind, const fs::path& path, const std::string& problem) {
  throw InputError(kind, path.string() + ": " + problem);
}

// A count as the file wrote it: whole numbers up to 1e18 exactly, larger
// ones (a corrupt header may say 1e109) in scientific notation.
std::string count_text(long double count) {
  if (count >= 0 && count < 1e18L && count == std::floor(count)) {
    return std::to_string(static_cast<unsigned long long>(count));
  }
  std::ostringstream out;
  out << std::setprecision(4) << static_cast<double>(count);
  return out.str();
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

namespace {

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

namespace {

struct PlyProperty {
  bool list = false;
  std::size_t size = 0;        // bytes of the scalar, or of each list item
  std::size_t count_size = 0;  // lists: bytes of the count
  bool count_signed = false;
};
struct PlyElement {
  std::string name;
  long double count = 0;
  std::size_t min_bytes = 0;  // binary: fixed scalars + list counts
  std::vector<PlyProperty> properties;
};

// Walks the body of a PLY whose lists have 32-bit counts: CGAL sizes each list
// by its count before reading it, so one corrupt count is a huge allocation.
// A face cannot have more corners than there are vertices, and no list more
// items than the file has bytes. Stops quietly where the file ends early (the
// parser then names the truncation).
void check_ply_lists(const fs::path& path, std::size_t body, const std::string& format,
                     const std::vector<PlyElement>& elements, std::uintmax_t file_bytes) {
  long double vertices = 0;
  for (const PlyElement& e : elements) {
    if (e.name == "vertex" || e.name == "vertices") vertices = e.count;
  }
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(body));
  const bool ascii = format == "ascii";
  const bool swap = format == "binary_big_endian";
  auto read_count = [&](const PlyProperty& p, long double& count) {
    if (ascii) return static_cast<bool>(in >> count);
    std::array<unsigned char, 8> bytes{};
    if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(p.count_size))) return false;
    if (swap) std::reverse(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(p.count_size));
    std::uint64_t raw = 0;
    for (std::size_t b = 0; b < p.count_size; ++b) raw |= static_cast<std::uint64_t>(bytes[b]) << (8 * b);
    const bool negative = p.count_signed && (raw >> (8 * p.count_size - 1)) != 0;
    count = negative ? -1.0L : static_cast<long double>(raw);
    return true;
  };
  auto skip = [&](long double items, std::size_t size) {
    if (!ascii) return static_cast<bool>(in.ignore(static_cast<std::streamsize>(items * static_cast<long double>(size))));
    std::string token;
    for (long double i = 0; i < items; ++i) {
      if (!(in >> token)) return false;
    }
    return true;
  };
  for (const PlyElement& e : elements) {
    const bool faces = e.name == "face" || e.name == "faces";
    const long double limit = faces ? std::max(vertices, 3.0L) : static_cast<long double>(file_bytes);
    for (long double item = 0; item < e.count; ++item) {
      for (const PlyProperty& p : e.properties) {
        if (!p.list) {
          if (!skip(1, p.size)) return;
          continue;
        }
        long double count = 0;
        if (!read_count(p, count)) return;
        if (count < 0 || count != std::floor(count) || count > limit) {
          fail(ErrorKind::kMalformedFile, path,
               "PLY " + e.name + " " + count_text(item) + " has a list of " + count_text(count) + " items" +
                   (faces ? ", more corners than the file's " + count_text(vertices) + " vertices"
                          : ", more than the file holds"));
        }
        if (!skip(count, p.size)) return;
      }
    }
  }
}

}  // namespace

void preflight_ply(const fs::path& path, std::uintmax_t file_bytes) {
  const std::string head = read_prefix(path, 1 << 16);
  if (head.rfind("ply", 0) != 0) {
    fail(ErrorKind::kMalformedFile, path, "does not start with 'ply': not a PLY file");
  }
  // Line by line as CGAL's reader takes the header: the format on line 2,
  // then one keyword per line up to the line whose keyword is end_header;
  // the body starts after that line's newline.
  std::istringstream lines(head);
  std::string line, format;
  std::vector<PlyElement> elements;
  bool has_face = false;
  int line_number = 0;
  std::size_t body = std::string::npos;
  std::size_t offset = 0;
  while (std::getline(lines, line)) {
    ++line_number;
    offset += line.size() + 1;
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (line_number == 1) continue;  // "ply", checked above
    if (line_number == 2) {
      std::string version;
      if (keyword != "format" || !(words >> format >> version)) {
        fail(ErrorKind::kMalformedFile, path, "PLY line 2 is not 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      }
      continue;
    }
    if (keyword.empty()) {
      fail(ErrorKind::kMalformedFile, path, "PLY header line " + std::to_string(line_number) + " is empty");
    }
    if (keyword == "end_header") {
      body = std::min(offset, head.size());  // a last line without its newline
      break;
    }
    if (keyword == "format") {
      // CGAL takes a later format line as the file's format: the body would
      // be read one way here and another there.
      fail(ErrorKind::kMalformedFile, path, "PLY header line " + std::to_string(line_number) + " repeats 'format'");
    }
    if (keyword == "element") {
      PlyElement e;
      std::string count;
      words >> e.name >> count;
      if (std::any_of(elements.begin(), elements.end(), [&](const PlyElement& other) { return other.name == e.name; })) {
        fail(ErrorKind::kMalformedFile, path,
             "PLY header line " + std::to_string(line_number) + " declares element '" + e.name + "' a second time");
      }
      try {
        std::size_t used = 0;
        e.count = std::stold(count, &used);
        if (used != count.size() || !(e.count >= 0) || e.count != std::floor(e.count)) throw std::invalid_argument(count);
      } catch (const std::exception&) {
        fail(ErrorKind::kMalformedFile, path, "PLY element '" + e.name + "' has an invalid count '" + count + "'");
      }
      has_face = has_face || e.name == "face" || e.name == "faces";
      elements.push_back(e);
    } else if (keyword == "property") {
      if (elements.empty()) {
        fail(ErrorKind::kMalformedFile, path,
             "PLY header line " + std::to_string(line_number) + " declares a property before any 'element'");
      }
      std::string type;
      words >> type;
      PlyProperty property;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type;
        property.list = true;
        property.count_size = ply_scalar_size(count_type);
        property.count_signed = count_type.find('u') == std::string::npos;
        property.size = ply_scalar_size(item_type);
        elements.back().min_bytes += property.count_size;
      } else {
        property.size = ply_scalar_size(type);
        elements.back().min_bytes += property.size;
      }
      if (property.size == 0 || (property.list && property.count_size == 0)) {
        fail(ErrorKind::kMalformedFile, path,
             "PLY header line " + std::to_string(line_number) + " has a property of an unknown type: '" + line + "'");
      }
      elements.back().properties.push_back(property);
    } else if (keyword != "comment" && keyword != "obj_info") {
      // Nothing else belongs in a PLY header. Binary bytes here mean a
      // broken header, which CGAL's reader would take its own way (it read
      // a later "format" out of such a line and then looped on garbage).
      std::string shown;
      for (const char c : keyword.substr(0, 24)) shown += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
      fail(ErrorKind::kMalformedFile, path,
           "PLY header line " + std::to_string(line_number) + " starts with '" + shown +
               "', which is not a PLY header keyword (element, property, comment, obj_info, end_header)");
    }
  }
  if (body == std::string::npos) {
    fail(ErrorKind::kMalformedFile, path, "has no 'end_header' line in its first 64 KiB: not a valid PLY header");
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
    fail(ErrorKind::kMalformedFile, path, "PLY format '" + format + "' is not ascii or binary");
  }
  if (!has_face) {
    fail(ErrorKind::kEmptyMesh, path, "PLY header declares no 'face' element: a point cloud, not a mesh");
  }
  long double needed = 0;
  std::string what;
  for (const PlyElement& e : elements) {
    if (e.count > std::numeric_limits<std::int32_t>::max()) {
      fail(ErrorKind::kSizeLimit, path,
           "PLY header declares " + count_text(e.count) + " " + e.name +
               " elements, beyond coverpath's 2^31 limit");
    }
    // CGAL loops over every item, so 2e7 items of nothing take minutes.
    if (e.properties.empty() && e.count > 0) {
      fail(ErrorKind::kMalformedFile, path,
           "PLY element '" + e.name + "' declares " + count_text(e.count) + " items but no properties");
    }
    // ASCII items take at least two characters per property ("0 ").
    const std::size_t per_item = format == "ascii" ? 2 * std::max<std::size_t>(e.properties.size(), 1) : e.min_bytes;
    needed += e.count * static_cast<long double>(per_item);
    what += (what.empty() ? "" : " and ") + count_text(e.count) + " " + e.name +
            " elements";
  }
  if (needed > static_cast<long double>(file_bytes)) fail_claim(path, what, needed, file_bytes);
  // Lists counted by 8 or 16 bits cannot ask for much; wider counts are
  // checked item by item before CGAL allocates them.
  const bool wide_lists = std::any_of(elements.begin(), elements.end(), [](const PlyElement& e) {
    return std::any_of(e.properties.begin(), e.properties.end(),
                       [](const PlyProperty& p) { return p.list && p.count_size > 2; });
  });
  if (wide_lists) check_ply_lists(path, body, format, elements, file_bytes);
}

void preflight_text(const fs::path& path) {
  if (looks_binary(read_prefix(path, 4096))) {
    fail(ErrorKind::kMalformedFile, path, "contains binary data: not a text OBJ file");
  }
}

void preflight_3mf(const fs::path& path) {
  // A 3MF is a zip of XML parts. Assimp asserts (aborts the process) on an
  // entry whose checksum is wrong, and inflates every part it reads in memory:
  // read each entry once here, checking its checksum and the total size.
  constexpr std::uint64_t kMaxInflatedBytes = 4ull << 30;
  const std::unique_ptr<void, int (*)(unzFile)> zip(unzOpen64(path.c_str()), unzClose);
  if (!zip) fail(ErrorKind::kMalformedFile, path, "is not a zip archive, so not a 3MF file (a 3MF is a zip of XML parts)");
  std::uint64_t inflated = 0;
  bool has_model = false;
  std::vector<char> buffer(1 << 16);
  for (int status = unzGoToFirstFile(zip.get()); status != UNZ_END_OF_LIST_OF_FILE; status = unzGoToNextFile(zip.get())) {
    if (status != UNZ_OK) fail(ErrorKind::kMalformedFile, path, "has a broken zip directory; the 3MF was cut short or damaged");
    std::array<char, 512> name{};
    unz_file_info64 info{};
    if (unzGetCurrentFileInfo64(zip.get(), &info, name.data(), name.size() - 1, nullptr, 0, nullptr, 0) != UNZ_OK) {
      fail(ErrorKind::kMalformedFile, path, "has a broken zip directory entry");
    }
    const std::string entry(name.data());
    has_model = has_model || (entry.size() > 6 && entry.compare(entry.size() - 6, 6, ".model") == 0);
    if (unzOpenCurrentFile(zip.get()) != UNZ_OK) {
      fail(ErrorKind::kMalformedFile, path, "has a zip part '" + entry + "' that cannot be opened (encrypted or an unknown compression)");
    }
    for (;;) {
      const int got = unzReadCurrentFile(zip.get(), buffer.data(), static_cast<unsigned>(buffer.size()));
      if (got < 0) {
        unzCloseCurrentFile(zip.get());
        fail(ErrorKind::kMalformedFile, path, "has a zip part '" + entry + "' whose data is damaged");
      }
      if (got == 0) break;
      inflated += static_cast<std::uint64_t>(got);
      if (inflated > kMaxInflatedBytes) {
        unzCloseCurrentFile(zip.get());
        fail(ErrorKind::kSizeLimit, path, "inflates to more than 4 GiB; coverpath does not read 3MF files that large");
      }
    }
    if (unzCloseCurrentFile(zip.get()) != UNZ_OK) {
      fail(ErrorKind::kMalformedFile, path, "has a zip part '" + entry + "' whose checksum is wrong: the file is damaged");
    }
  }
  if (!has_model) {
    fail(ErrorKind::kMalformedFile, path, "holds no 3D model part (such as 3D/3dmodel.model): not a 3MF package");
  }
}

}  // namespace coverpath::detail
