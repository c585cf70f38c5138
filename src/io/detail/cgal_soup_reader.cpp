// The only translation unit that includes CGAL's IO headers.
#include "polygon_soup.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/OFF.h>
#include <CGAL/IO/PLY.h>
#include <CGAL/IO/STL.h>
#include <CGAL/version.h>

#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>

namespace coverpath::detail {
namespace {

using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;

std::string cgal_name(const char* what) {
  return std::string("CGAL ") + CGAL_VERSION_STR + " " + what;
}

// CGAL's readers explain a rejection only on std::cerr (verbose mode). Capture
// that text for our error message instead of letting it reach the terminal.
// std::cerr is process-wide, hence the lock.
class CaptureCgalMessages {
 public:
  explicit CaptureCgalMessages(PolygonSoup& soup)
      : lock_(mutex()), soup_(soup), old_err_(std::cerr.rdbuf(err_.rdbuf())), old_out_(std::cout.rdbuf(out_.rdbuf())) {}
  ~CaptureCgalMessages() {
    std::cerr.rdbuf(old_err_);
    std::cout.rdbuf(old_out_);
    std::string line;
    std::istringstream lines(err_.str());
    while (std::getline(lines, line)) {
      if (!line.empty()) soup_.library_messages.push_back(line);
    }
  }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  PolygonSoup& soup_;
  std::ostringstream err_, out_;
  std::streambuf* old_err_;
  std::streambuf* old_out_;
};

template <typename Index>
void move_into(std::vector<Point>& points, std::vector<std::vector<Index>>& polygons, PolygonSoup& soup) {
  soup.points.reserve(points.size());
  for (const Point& p : points) soup.points.push_back({p.x(), p.y(), p.z()});
  soup.polygons.reserve(polygons.size());
  for (const auto& poly : polygons) soup.polygons.emplace_back(poly.begin(), poly.end());
}

}  // namespace

bool read_ply_cgal(const std::filesystem::path& path, PolygonSoup& soup) {
  soup.reader = cgal_name("read_PLY (polygon soup)");
  std::ifstream in(path, std::ios::binary);
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  CaptureCgalMessages capture(soup);
  if (!in || !CGAL::IO::read_PLY(in, points, polygons, CGAL::parameters::verbose(true))) return false;
  move_into(points, polygons, soup);
  return true;
}

bool read_off_cgal(const std::filesystem::path& path, PolygonSoup& soup) {
  soup.reader = cgal_name("read_OFF (polygon soup)");
  std::ifstream in(path, std::ios::binary);
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  CaptureCgalMessages capture(soup);
  if (!in || !CGAL::IO::read_OFF(in, points, polygons, CGAL::parameters::verbose(true))) return false;
  move_into(points, polygons, soup);
  return true;
}

bool read_obj_cgal(const std::filesystem::path& path, PolygonSoup& soup) {
  soup.reader = cgal_name("read_OBJ (polygon soup)");
  std::ifstream in(path);
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  CaptureCgalMessages capture(soup);
  if (!in || !CGAL::IO::read_OBJ(in, points, polygons, CGAL::parameters::verbose(true))) return false;
  move_into(points, polygons, soup);
  return true;
}

bool read_stl_cgal(const std::filesystem::path& path, bool stl_binary, PolygonSoup& soup) {
  soup.reader = cgal_name(stl_binary ? "binary STL parser" : "ASCII STL parser");
  std::ifstream in(path, std::ios::binary);
  std::vector<Point> points;
  std::vector<std::array<std::size_t, 3>> triangles;
  if (!in) return false;
  // CGAL's public read_STL picks ASCII whenever the header starts with "solid"
  // and, on failure, retries as binary on top of what it already read. We know
  // the flavour from the file size, so call the matching parser directly.
  CaptureCgalMessages capture(soup);
  const bool ok = stl_binary ? CGAL::IO::internal::parse_binary_STL(in, points, triangles, true)
                             : CGAL::IO::internal::parse_ASCII_STL(in, points, triangles, true);
  if (!ok) return false;
  soup.points.reserve(points.size());
  for (const Point& p : points) soup.points.push_back({p.x(), p.y(), p.z()});
  soup.polygons.reserve(triangles.size());
  for (const auto& t : triangles) soup.polygons.push_back({static_cast<std::int64_t>(t[0]),
                                                           static_cast<std::int64_t>(t[1]),
                                                           static_cast<std::int64_t>(t[2])});
  return true;
}

}  // namespace coverpath::detail
