#include "coverpath/report/thumbnail.h"

#include "coverpath/core/exceptions.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace coverpath {
namespace {

// The view: from the front right, above, looking at the part's centre.
const Eigen::Vector3d kTowardsViewer = Eigen::Vector3d(1.0, -0.9, 0.8).normalized();

void put_u32(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 0xFFu));
}

void put_chunk(std::string& out, const char (&type)[5], const std::string& data) {
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.append(type, 4);
  out += data;
  const auto* bytes = reinterpret_cast<const Bytef*>(out.data() + start);
  put_u32(out, static_cast<std::uint32_t>(crc32(0L, bytes, static_cast<uInt>(out.size() - start))));
}

// An 8-bit RGBA PNG of width × height pixels (rows top first).
std::string encode_png(const std::vector<std::array<std::uint8_t, 4>>& pixels, int width, int height) {
  std::string rows;
  rows.reserve(static_cast<std::size_t>(height) * (1 + 4 * static_cast<std::size_t>(width)));
  for (int y = 0; y < height; ++y) {
    rows.push_back('\0');  // filter: none
    for (int x = 0; x < width; ++x) {
      const auto& p = pixels[static_cast<std::size_t>(y) * width + x];
      rows.append(reinterpret_cast<const char*>(p.data()), 4);
    }
  }
  uLongf packed_size = compressBound(static_cast<uLong>(rows.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(rows.data()),
                static_cast<uLong>(rows.size()), 9) != Z_OK) {
    throw Error(ErrorKind::kInternal, "thumbnail: zlib could not compress the picture");
  }
  packed.resize(packed_size);

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  put_u32(header, static_cast<std::uint32_t>(width));
  put_u32(header, static_cast<std::uint32_t>(height));
  header += std::string("\x08\x06\x00\x00\x00", 5);  // 8 bits, RGBA, deflate, no filter set, no interlace
  put_chunk(png, "IHDR", header);
  put_chunk(png, "IDAT", packed);
  put_chunk(png, "IEND", std::string());
  return png;
}

}  // namespace

std::string render_thumbnail_png(const TriMesh& mesh, std::span<const std::uint8_t> marked,
                                 const ThumbnailOptions& options) {
  if (options.size_px < 16 || options.size_px > 1024) {
    throw OptionError("thumbnail: size_px " + std::to_string(options.size_px) + " is outside [16, 1024]");
  }
  if (!options.rotation.allFinite() ||
      !(options.rotation.transpose() * options.rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) {
    throw OptionError("thumbnail: the rotation is not a rotation matrix");
  }
  if (options.supersample < 1 || options.supersample > 4) {
    throw OptionError("thumbnail: supersample " + std::to_string(options.supersample) + " is outside [1, 4]");
  }
  if (!marked.empty() && marked.size() != static_cast<std::size_t>(mesh.num_faces())) {
    throw OptionError("thumbnail: " + std::to_string(marked.size()) + " marks for " +
                      std::to_string(mesh.num_faces()) + " faces");
  }
  const int size = options.size_px, ss = options.supersample, fine = size * ss;

  // Screen axes: right and up on the image, depth towards the viewer.
  const Eigen::Vector3d up_world = Eigen::Vector3d::UnitZ();
  // The view's axes in the part's frame, so that vertices and normals need not be turned.
  const Eigen::Matrix3d& turn = options.rotation;
  const Eigen::Vector3d towards = turn.transpose() * kTowardsViewer;
  const Eigen::Vector3d right = turn.transpose() * up_world.cross(kTowardsViewer).normalized();
  const Eigen::Vector3d up = towards.cross(right);
  const auto vertices = mesh.vertices();
  std::vector<Eigen::Vector3d> screen(static_cast<std::size_t>(mesh.num_vertices()));
  Eigen::AlignedBox2d extent;
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = vertices.row(v).transpose();
    screen[v] = Eigen::Vector3d(right.dot(p), up.dot(p), towards.dot(p));
    extent.extend(screen[v].head<2>());
  }
  // The part fills the picture but a margin, centred, its aspect kept.
  const double span = extent.isEmpty() ? 0.0 : extent.sizes().maxCoeff();
  const double scale = span > 0.0 ? 0.92 * fine / span : 0.0;
  const Eigen::Vector2d centre = extent.isEmpty() ? Eigen::Vector2d(Eigen::Vector2d::Zero()) : Eigen::Vector2d(extent.center());
  for (Eigen::Vector3d& s : screen) {
    s.x() = 0.5 * fine + (s.x() - centre.x()) * scale;
    s.y() = 0.5 * fine - (s.y() - centre.y()) * scale;  // image rows grow downwards
  }

  std::vector<double> depth(static_cast<std::size_t>(fine) * fine, -std::numeric_limits<double>::infinity());
  std::vector<std::array<float, 3>> colour(depth.size(), {0.0f, 0.0f, 0.0f});
  const auto faces = mesh.faces();
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d& a = screen[faces(f, 0)];
    const Eigen::Vector3d& b = screen[faces(f, 1)];
    const Eigen::Vector3d& c = screen[faces(f, 2)];
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (!(std::abs(area) > 1e-12)) continue;  // edge-on or degenerate
    const Eigen::Vector3d n = mesh.normal(f);
    const double facing = std::abs(n.dot(towards));  // both sides lit: open parts show their inside
    const bool mark = !marked.empty() && marked[f] != 0;
    const std::array<double, 3> base = mark ? std::array<double, 3>{0.93, 0.49, 0.13} : std::array<double, 3>{0.55, 0.63, 0.74};
    const double light = 0.28 + 0.72 * facing;
    const std::array<float, 3> shade{static_cast<float>(base[0] * light), static_cast<float>(base[1] * light),
                                     static_cast<float>(base[2] * light)};
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(fine - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(fine - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double wa = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / area;
        const double wb = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < 0.0 || wb < 0.0 || wc < 0.0) continue;
        const double z = wa * a.z() + wb * b.z() + wc * c.z();
        const std::size_t at = static_cast<std::size_t>(y) * fine + x;
        if (z <= depth[at]) continue;
        depth[at] = z;
        colour[at] = shade;
      }
    }
  }

  // Each pixel averages its ss × ss samples (colour weighted by coverage).
  std::vector<std::array<std::uint8_t, 4>> pixels(static_cast<std::size_t>(size) * size, {0, 0, 0, 0});
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      std::array<double, 3> sum{0.0, 0.0, 0.0};
      int covered = 0;
      for (int sy = 0; sy < ss; ++sy) {
        for (int sx = 0; sx < ss; ++sx) {
          const std::size_t at = static_cast<std::size_t>(y * ss + sy) * fine + (x * ss + sx);
          if (!std::isfinite(depth[at])) continue;
          ++covered;
          for (int k = 0; k < 3; ++k) sum[k] += colour[at][k];
        }
      }
      if (covered == 0) continue;
      auto& p = pixels[static_cast<std::size_t>(y) * size + x];
      for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>(std::lround(255.0 * sum[k] / covered));
      p[3] = static_cast<std::uint8_t>(std::lround(255.0 * covered / (ss * ss)));
    }
  }
  return encode_png(pixels, size, size);
}

}  // namespace coverpath
