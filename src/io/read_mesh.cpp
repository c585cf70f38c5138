#include "coverpath/io/read_mesh.h"

#include "coverpath/core/exceptions.h"
#include "detail/polygon_soup.h"
#include "detail/preflight.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

namespace coverpath {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail(ErrorKind kind, const fs::path& path, const std::string& problem) {
  throw InputError(kind, path.string() + ": " + problem);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

MeshFormat format_from_extension(const fs::path& path) {
  const std::string ext = lower(path.extension().string());
  if (ext == ".stl") return MeshFormat::kStl;
  if (ext == ".ply") return MeshFormat::kPly;
  if (ext == ".obj") return MeshFormat::kObj;
  if (ext == ".off") return MeshFormat::kOff;
  if (ext == ".3mf") return MeshFormat::kThreeMf;
  return MeshFormat::kOther;
}

std::string format_number(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  return s.str();
}

// Checks that the path is a readable regular file and returns its size.
std::uintmax_t check_file(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec == std::errc::permission_denied) {
    fail(ErrorKind::kFileUnreadable, path, "cannot be reached: permission denied on a folder of its path");
  }
  if (ec || !fs::exists(status)) fail(ErrorKind::kFileNotFound, path, "no such file; check the path");
  if (fs::is_directory(status)) fail(ErrorKind::kNotAFile, path, "is a directory, not a mesh file");
  if (!fs::is_regular_file(status)) fail(ErrorKind::kNotAFile, path, "is not a regular file (a device, pipe or socket)");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) fail(ErrorKind::kFileUnreadable, path, "cannot read its size: " + ec.message());
  std::ifstream probe(path, std::ios::binary);
  if (!probe) fail(ErrorKind::kFileUnreadable, path, "cannot be opened for reading; check its permissions");
  char c;
  if (size > 0 && !probe.read(&c, 1)) fail(ErrorKind::kFileUnreadable, path, "cannot be read (I/O error)");
  return size;
}

// Fan-triangulates the soup into vertex and face arrays; polygons with fewer
// than three corners cannot be kept and are reported as a malformed file.
std::pair<Vertices, Faces> to_arrays(const fs::path& path, detail::PolygonSoup& soup) {
  std::int64_t num_triangles = 0, num_polygons = 0;
  for (const auto& poly : soup.polygons) {
    if (poly.size() < 3) {
      fail(ErrorKind::kMalformedFile, path,
           "a face has " + std::to_string(poly.size()) + " corner(s); every face needs at least 3");
    }
    num_triangles += static_cast<std::int64_t>(poly.size()) - 2;
    num_polygons += poly.size() > 3 ? 1 : 0;
  }
  if (num_triangles > std::numeric_limits<std::int32_t>::max() ||
      soup.points.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    fail(ErrorKind::kSizeLimit, path, "has more than 2^31 triangles or vertices, beyond what coverpath handles");
  }
  const auto nv = static_cast<std::int64_t>(soup.points.size());
  Vertices vertices(nv, 3);
  for (std::int64_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) vertices(v, k) = soup.points[v][k];
  }
  Faces faces(num_triangles, 3);
  std::int64_t t = 0;
  for (std::size_t p = 0; p < soup.polygons.size(); ++p) {
    const auto& poly = soup.polygons[p];
    for (const std::int64_t index : poly) {
      if (index < 0 || index >= nv) {
        fail(ErrorKind::kInvalidMesh, path,
             "face " + std::to_string(p) + " refers to vertex " + std::to_string(index) + ", but the file has " +
                 std::to_string(nv) + " vertices; the file is corrupt");
      }
    }
    for (std::size_t k = 1; k + 1 < poly.size(); ++k, ++t) {
      faces(t, 0) = static_cast<std::int32_t>(poly[0]);
      faces(t, 1) = static_cast<std::int32_t>(poly[k]);
      faces(t, 2) = static_cast<std::int32_t>(poly[k + 1]);
    }
  }
  if (num_polygons > 0) {
    soup.notes.push_back("fan-triangulated " + std::to_string(num_polygons) + " polygons with more than 3 corners");
  }
  soup.points.clear();
  soup.polygons.clear();
  return {std::move(vertices), std::move(faces)};
}

// Bounding-box diagonal over the vertices that faces reference.
double referenced_diagonal(const Vertices& vertices, const Faces& faces) {
  Eigen::AlignedBox3d box;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = vertices.row(faces(f, k)).transpose();
      if (p.allFinite()) box.extend(p);
    }
  }
  return box.isEmpty() ? 0.0 : box.diagonal().norm();
}

}  // namespace

const char* to_string(Units units) {
  switch (units) {
    case Units::kAuto: return "auto";
    case Units::kMetres: return "m";
    case Units::kMillimetres: return "mm";
    case Units::kCentimetres: return "cm";
    case Units::kInches: return "in";
  }
  return "?";
}

const std::vector<std::string>& unit_names() {
  static const std::vector<std::string> names = {"auto", "m", "mm", "cm", "in"};
  return names;
}

Units parse_units(const std::string& text) {
  for (const Units u : {Units::kAuto, Units::kMetres, Units::kMillimetres, Units::kCentimetres, Units::kInches}) {
    if (text == to_string(u)) return u;
  }
  throw OptionError("--units must be auto, m, mm, cm or in, not '" + text + "'");
}

double metres_per_unit(Units units) {
  switch (units) {
    case Units::kAuto:
    case Units::kMetres: return 1.0;
    case Units::kMillimetres: return 1e-3;
    case Units::kCentimetres: return 1e-2;
    case Units::kInches: return 0.0254;
  }
  return 1.0;
}

const char* to_string(MeshFormat format) {
  switch (format) {
    case MeshFormat::kStl: return "stl";
    case MeshFormat::kPly: return "ply";
    case MeshFormat::kObj: return "obj";
    case MeshFormat::kOff: return "off";
    case MeshFormat::kThreeMf: return "3mf";
    case MeshFormat::kOther: return "other";
  }
  return "?";
}

namespace {

// SHA-256 of what `feed` hands to its callback, as lowercase hex.
template <typename Feed>
std::string sha256_of(Feed&& feed) {
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) {
    throw Error(ErrorKind::kInternal, "OpenSSL could not start a SHA-256 digest");
  }
  feed([&](const char* data, std::size_t size) { EVP_DigestUpdate(ctx.get(), data, size); });
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_DigestFinal_ex(ctx.get(), digest, &length);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned i = 0; i < length; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

}  // namespace

std::string sha256_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(ErrorKind::kFileUnreadable, path, "cannot be opened to compute its checksum");
  std::string digest = sha256_of([&](auto&& update) {
    std::vector<char> buffer(1 << 20);
    while (in) {
      in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      if (in.gcount() > 0) update(buffer.data(), static_cast<std::size_t>(in.gcount()));
    }
  });
  if (in.bad()) fail(ErrorKind::kFileUnreadable, path, "read error while computing its checksum");
  return digest;
}

std::string sha256_hex(std::string_view bytes) {
  return sha256_of([&](auto&& update) { update(bytes.data(), bytes.size()); });
}

LoadedMesh read_mesh(const fs::path& path, const ReadOptions& options) {
  if (!(options.auto_mm_diagonal_threshold > 0.0)) {
    throw OptionError("auto_mm_diagonal_threshold must be positive");
  }
  LoadedMesh out;
  out.path = path;
  out.file_bytes = check_file(path);
  if (out.file_bytes == 0) fail(ErrorKind::kEmptyMesh, path, "is empty (0 bytes)");
  out.format = format_from_extension(path);

  detail::PolygonSoup soup;
  bool ok = false;
  std::string library_error;
  // The parsers are libraries: whatever they throw becomes an InputError
  // naming the file, so no input takes the process down.
  try {
    switch (out.format) {
      case MeshFormat::kStl: {
        const bool binary = detail::preflight_stl(path, out.file_bytes);
        ok = detail::read_stl_cgal(path, binary, soup);
        break;
      }
      case MeshFormat::kPly:
        detail::preflight_ply(path, out.file_bytes);
        ok = detail::read_ply_cgal(path, soup);
        break;
      case MeshFormat::kOff:
        detail::read_off(path, out.file_bytes, soup);
        ok = true;
        break;
      case MeshFormat::kObj:
        detail::preflight_text(path);
        ok = detail::read_obj_cgal(path, soup);
        break;
      case MeshFormat::kThreeMf:
        detail::preflight_3mf(path);
        ok = detail::read_assimp(path, soup, library_error);
        break;
      case MeshFormat::kOther:
        if (!detail::assimp_supports(path)) {
          fail(ErrorKind::kUnsupportedFormat, path,
               "unknown mesh format '" + path.extension().string() +
                   "'; coverpath reads .stl .ply .obj .off .3mf and the formats Assimp knows");
        }
        ok = detail::read_assimp(path, soup, library_error);
        break;
    }
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    fail(ErrorKind::kSizeLimit, path, "needs more memory than there is to parse; is a count in it corrupt?");
  } catch (const std::exception& e) {
    fail(ErrorKind::kMalformedFile, path, std::string("is not a valid ") + to_string(out.format) + " file: the parser failed (" + e.what() + ")");
  }
  if (!ok && library_error.empty() && !soup.library_messages.empty()) {
    // The parser's last words name the problem best ("invalid face index").
    library_error = soup.library_messages.back();
    const auto colon = library_error.find(": ");
    if (library_error.rfind("error", 0) == 0 || library_error.rfind("warning", 0) == 0) {
      library_error = colon == std::string::npos ? library_error : library_error.substr(colon + 2);
    }
    library_error = "the parser (" + soup.reader + ") reports: " + library_error;
  }
  if (!ok) {
    fail(ErrorKind::kMalformedFile, path,
         std::string("is not a valid ") + to_string(out.format) + " file" +
             (library_error.empty() ? ": the parser rejected it (a face index out of range, a truncated file or a syntax error)" : ": " + library_error));
  }
  if (soup.polygons.empty()) {
    fail(ErrorKind::kEmptyMesh, path,
         soup.points.empty() ? "contains no vertices and no faces; is it a mesh?"
                             : "contains " + std::to_string(soup.points.size()) +
                                   " vertices but no faces (a point cloud?); coverpath needs a triangle mesh");
  }
  out.reader = soup.reader;
  auto [vertices, faces] = to_arrays(path, soup);
  out.sha256 = sha256_file(path);

  // Units: everything inside is metres.
  const double diagonal = referenced_diagonal(vertices, faces);
  switch (options.units) {
    case Units::kMetres:
    case Units::kMillimetres:
    case Units::kCentimetres:
    case Units::kInches:
      out.units = options.units;
      out.units_reason = std::string("given (--units ") + to_string(options.units) + ")";
      break;
    case Units::kAuto:
      if (diagonal > options.auto_mm_diagonal_threshold) {
        out.units = Units::kMillimetres;
        out.units_reason = "auto: bounding-box diagonal " + format_number(diagonal) + " > " +
                           format_number(options.auto_mm_diagonal_threshold) + ", taken as millimetres";
      } else {
        out.units = Units::kMetres;
        out.units_reason = "auto: bounding-box diagonal " + format_number(diagonal) + " <= " +
                           format_number(options.auto_mm_diagonal_threshold) + ", taken as metres";
      }
      break;
  }
  out.scale_to_metres = metres_per_unit(out.units);
  if (out.scale_to_metres != 1.0) vertices *= out.scale_to_metres;
  TriMesh mesh;
  try {
    mesh = TriMesh(std::move(vertices), std::move(faces));
  } catch (const Error& e) {
    fail(e.kind(), path, std::string(e.what()) + "; the file is corrupt");
  }
  out.report = analyze_mesh(mesh);

  if (options.repair) {
    RepairResult repaired = repair_mesh(mesh);
    out.repairs = std::move(repaired.actions);
    out.original_face = std::move(repaired.original_face);
    if (repaired.mesh.empty()) {
      fail(ErrorKind::kEmptyMesh, path, "has no faces left after dropping degenerate and duplicate faces");
    }
    out.mesh = std::move(repaired.mesh);
  } else {
    out.original_face.resize(static_cast<std::size_t>(mesh.num_faces()));
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) out.original_face[f] = f;
    out.mesh = std::move(mesh);
  }
  out.notes = std::move(soup.notes);
  // Inward normals would put every viewpoint inside the part: turn them out, and say so.
  OrientResult oriented = orient_outward(out.mesh, out.report.consistently_oriented);
  if (oriented.flipped_components > 0) {
    out.mesh = std::move(oriented.mesh);
    out.notes.push_back("reversed the winding of " + std::to_string(oriented.flipped_faces) + " faces: " +
                        std::to_string(oriented.flipped_components) +
                        " closed component(s) had normals pointing inwards (negative enclosed volume)");
  }
  return out;
}

}  // namespace coverpath
