// ASCII OFF (Geomview's Object File Format), read by coverpath itself.
//
// CGAL 5.5's OFF scanner trusts what the file says: corner counts size
// allocations, indices are cast unchecked, colours index a table, and its
// texture-coordinate path reads out of bounds. Fuzzing found a new way in
// every few minutes, so OFF gets a reader of its own: one pass over the file
// in memory, every number checked where it is read, every refusal naming the
// line. CGAL's read_OFF stays as the oracle in tests/io/off_reader_test.cpp.
//
// The grammar read ([ST][C][N][4][n]OFF, as Geomview writes it):
//   header   magic [BINARY]; nOFF then the dimension; then #vertices #faces [#edges]
//   vertex   x y z [w if 4] [nx ny nz if N] [colour if C] [s t if ST]
//   face     k i_1 .. i_k [colour: at most 4 numbers]
// '#' starts a comment to the end of its line. A vertex or a face is the rest
// of its own line; the first vertex may follow the counts on their line.
#include "polygon_soup.h"
#include "preflight.h"

#include "coverpath/core/exceptions.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace coverpath::detail {
namespace fs = std::filesystem;
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The file's lines, comments removed, blank lines skipped.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : rest_(text) {}

  // The next line with content, or nothing at the end of the file.
  std::optional<std::string_view> next() {
    while (!rest_.empty()) {
      const std::size_t end = rest_.find('\n');
      std::string_view line = rest_.substr(0, end);
      rest_ = end == std::string_view::npos ? std::string_view() : rest_.substr(end + 1);
      ++number_;
      line = line.substr(0, line.find('#'));
      if (line.find_first_not_of(" \t\r\v\f") != std::string_view::npos) return line;
    }
    return std::nullopt;
  }
  // 1-based number of the line next() returned last.
  std::int64_t number() const { return number_; }

 private:
  std::string_view rest_;
  std::int64_t number_ = 0;
};

// Whitespace-separated words of one line.
class Words {
 public:
  explicit Words(std::string_view line = {}) : rest_(line) {}
  std::optional<std::string_view> next() {
    std::size_t begin = 0;
    while (begin < rest_.size() && is_blank(rest_[begin])) ++begin;
    if (begin == rest_.size()) return std::nullopt;
    std::size_t end = begin;
    while (end < rest_.size() && !is_blank(rest_[end])) ++end;
    const std::string_view word = rest_.substr(begin, end - begin);
    rest_ = rest_.substr(end);
    return word;
  }
  bool empty() const { return rest_.find_first_not_of(" \t\r\v\f") == std::string_view::npos; }

 private:
  std::string_view rest_;
};

std::optional<double> parse_real(std::string_view word) {
  if (word.size() > 1 && word[0] == '+') word.remove_prefix(1);  // from_chars takes no '+'
  double x = 0.0;
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), x);
  if (ec != std::errc() || end != word.data() + word.size()) return std::nullopt;
  return x;
}

std::optional<std::int64_t> parse_whole(std::string_view word) {
  if (word.size() > 1 && word[0] == '+') word.remove_prefix(1);
  std::int64_t n = 0;
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), n);
  if (ec != std::errc() || end != word.data() + word.size()) return std::nullopt;
  return n;
}

// What the magic's prefixes say each vertex line carries.
struct Magic {
  bool texture = false;      // ST
  bool colour = false;       // C
  bool normal = false;       // N
  bool homogeneous = false;  // 4
  bool dimension = false;    // n: the dimension follows the magic
};

std::optional<Magic> parse_magic(std::string_view word) {
  Magic m;
  auto take = [&](std::string_view prefix) {
    if (word.substr(0, prefix.size()) != prefix) return false;
    word.remove_prefix(prefix.size());
    return true;
  };
  m.texture = take("ST");
  m.colour = take("C");
  m.normal = take("N");
  m.homogeneous = take("4");
  m.dimension = take("n");
  if (word != "OFF") return std::nullopt;
  return m;
}

std::string quoted(std::string_view word) {
  constexpr std::size_t kShown = 24;
  return "'" + std::string(word.substr(0, kShown)) + (word.size() > kShown ? "...'" : "'");
}

class OffParser {
 public:
  OffParser(const fs::path& path, std::string_view text, std::uintmax_t file_bytes)
      : path_(path), text_(text), lines_(text), file_bytes_(file_bytes) {}

  void read(PolygonSoup& soup) {
    read_header();
    if (text_.find('\0') != std::string_view::npos) {
      fail(ErrorKind::kMalformedFile, path_, "contains binary data (a zero byte): not an ASCII OFF file");
    }
    read_vertices(soup);
    read_faces(soup);
  }

 private:
  [[noreturn]] void fail_here(ErrorKind kind, const std::string& problem) const {
    fail(kind, path_, "line " + std::to_string(lines_.number()) + ": " + problem);
  }

  // The next word of the header, which may run over several lines.
  std::optional<std::string_view> header_word() {
    for (;;) {
      if (auto word = words_.next()) return word;
      auto line = lines_.next();
      if (!line) return std::nullopt;
      words_ = Words(*line);
    }
  }

  void read_header() {
    const auto first = header_word();
    const auto magic = first ? parse_magic(*first) : std::nullopt;
    if (!magic) fail(ErrorKind::kMalformedFile, path_, "does not start with 'OFF' (or COFF, NOFF, 4OFF, nOFF...): not an OFF file");
    magic_ = *magic;
    magic_text_ = std::string(*first);
    auto word = header_word();
    if (word && word->substr(0, 6) == "BINARY") {
      fail(ErrorKind::kUnsupportedFormat, path_,
           "is a binary OFF, which coverpath does not read; convert it to ASCII OFF, PLY or STL (meshlab, or any "
           "mesh tool, does)");
    }
    if (magic_.dimension) {
      if (!word || *word != "3") {
        fail_here(ErrorKind::kMalformedFile, "the nOFF header gives the dimension " + (word ? quoted(*word) : "nothing") +
                                                 "; coverpath reads meshes in 3 dimensions");
      }
      word = header_word();
    }
    num_vertices_ = header_count(word, "vertex");
    num_faces_ = header_count(header_word(), "face");
    // The edge count is not used; Geomview writes it, some exporters leave it out.
    if (auto edges = words_.next(); edges && !parse_whole(*edges)) {
      fail_here(ErrorKind::kMalformedFile, "the OFF header's edge count " + quoted(*edges) + " is not a whole number");
    }
    // Text: a vertex takes at least "0 0 0\n", a face at least "3 0 1 2\n".
    const long double needed = 6.0L * num_vertices_ + 8.0L * num_faces_;
    if (needed > static_cast<long double>(file_bytes_)) {
      fail_claim(path_, count_text(num_vertices_) + " vertices and " + count_text(num_faces_) + " faces", needed, file_bytes_);
    }
  }

  std::int64_t header_count(std::optional<std::string_view> word, const char* what) {
    if (!word) {
      fail(ErrorKind::kMalformedFile, path_, std::string("ends in its header, before the ") + what + " count");
    }
    const auto n = parse_whole(*word);
    if (!n || *n < 0) {
      fail_here(ErrorKind::kMalformedFile, std::string("the OFF header's ") + what + " count " + quoted(*word) +
                                               " is not a whole number of 0 or more");
    }
    if (*n > std::numeric_limits<std::int32_t>::max()) {
      fail_here(ErrorKind::kSizeLimit, std::string("the OFF header declares ") + count_text(static_cast<long double>(*n)) +
                                           " " + what + "s, more than 2^31; coverpath reads up to 2^31 - 1");
    }
    return *n;
  }

  // The next item's words: the rest of the counts' line first, then a line each.
  Words item_words(const char* what, std::int64_t index, std::int64_t count) {
    if (!words_.empty()) return std::exchange(words_, Words());
    auto line = lines_.next();
    if (!line) {
      fail(ErrorKind::kMalformedFile, path_,
           "ends after " + std::to_string(index) + " of its " + std::to_string(count) + " " + what +
               ": it is cut short; export it again");
    }
    return Words(*line);
  }

  void read_vertices(PolygonSoup& soup) {
    const int position = magic_.homogeneous ? 4 : 3;
    const int needed = position + (magic_.normal ? 3 : 0) + (magic_.texture ? 2 : 0);
    soup.points.reserve(static_cast<std::size_t>(num_vertices_));
    double numbers[4];
    for (std::int64_t v = 0; v < num_vertices_; ++v) {
      Words words = item_words("vertices", v, num_vertices_);
      int count = 0;
      while (auto word = words.next()) {
        const auto x = parse_real(*word);
        if (!x) {
          fail_here(ErrorKind::kMalformedFile, "OFF vertex " + std::to_string(v) + " has " + quoted(*word) +
                                                   " where a number belongs");
        }
        if (count < position) {
          if (!std::isfinite(*x)) {
            fail_here(ErrorKind::kMalformedFile,
                      "OFF vertex " + std::to_string(v) + " has the coordinate " + quoted(*word) + ", not a finite number");
          }
          numbers[count] = *x;
        }
        ++count;
      }
      if (count < needed) {
        fail_here(ErrorKind::kMalformedFile, "OFF vertex " + std::to_string(v) + " has " + std::to_string(count) +
                                                 " numbers; a vertex of '" + magic_text_ + "' needs at least " +
                                                 std::to_string(needed));
      }
      if (magic_.homogeneous) {
        const double w = numbers[3];
        if (w == 0.0) {
          fail_here(ErrorKind::kMalformedFile,
                    "OFF vertex " + std::to_string(v) + " has the homogeneous coordinate 0 (a point at infinity)");
        }
        numbers[0] /= w, numbers[1] /= w, numbers[2] /= w;
        if (!std::isfinite(numbers[0]) || !std::isfinite(numbers[1]) || !std::isfinite(numbers[2])) {
          fail_here(ErrorKind::kMalformedFile, "OFF vertex " + std::to_string(v) +
                                                   " divided by its homogeneous coordinate is not finite");
        }
      }
      soup.points.push_back({numbers[0], numbers[1], numbers[2]});
    }
  }

  void read_faces(PolygonSoup& soup) {
    soup.polygons.reserve(static_cast<std::size_t>(num_faces_));
    for (std::int64_t f = 0; f < num_faces_; ++f) {
      Words words = item_words("faces", f, num_faces_);
      const std::string_view first = *words.next();
      const auto corners = parse_whole(first);
      if (!corners || *corners < 0) {
        fail_here(ErrorKind::kMalformedFile, "OFF face " + std::to_string(f) + " starts with " + quoted(first) +
                                                 " where its number of corners belongs");
      }
      if (*corners < 3) {
        fail_here(ErrorKind::kMalformedFile, "OFF face " + std::to_string(f) + " has " + std::to_string(*corners) +
                                                 " corners; a face needs at least 3");
      }
      if (*corners > std::max<std::int64_t>(num_vertices_, 3)) {
        fail_here(ErrorKind::kMalformedFile, "OFF face " + std::to_string(f) + " claims " + std::to_string(*corners) +
                                                 " corners, more than the file's " + std::to_string(num_vertices_) +
                                                 " vertices");
      }
      std::vector<std::int64_t> polygon(static_cast<std::size_t>(*corners));
      for (std::int64_t k = 0; k < *corners; ++k) {
        const auto word = words.next();
        if (!word) {
          fail_here(ErrorKind::kMalformedFile, "OFF face " + std::to_string(f) + " lists " + std::to_string(k) +
                                                   " of its " + std::to_string(*corners) + " corners on its line");
        }
        const auto index = parse_whole(*word);
        if (!index || *index < 0 || *index >= num_vertices_) {
          fail_here(ErrorKind::kMalformedFile,
                    "OFF face " + std::to_string(f) + " names vertex " + std::string(word->substr(0, 24)) + ", not one of the file's " +
                        std::to_string(num_vertices_) + " (0 to " + std::to_string(num_vertices_ - 1) + ")");
        }
        polygon[static_cast<std::size_t>(k)] = *index;
      }
      // What follows the corners is the face's colour: an index into a colour
      // map, or 3-4 components. coverpath does not use it.
      int colour = 0;
      while (auto word = words.next()) {
        if (!parse_real(*word)) {
          fail_here(ErrorKind::kMalformedFile, "OFF face " + std::to_string(f) + " has " + quoted(*word) +
                                                   " after its corners, where a colour's number belongs");
        }
        ++colour;
      }
      if (colour > 4) {
        fail_here(ErrorKind::kMalformedFile,
                  "OFF face " + std::to_string(f) + " has " + std::to_string(colour) + " numbers after its " +
                      std::to_string(*corners) + " corners, more than a colour's 4: is its corner count right?");
      }
      soup.polygons.push_back(std::move(polygon));
    }
  }

  const fs::path& path_;
  std::string_view text_;
  LineCursor lines_;
  Words words_;
  std::uintmax_t file_bytes_;
  Magic magic_;
  std::string magic_text_;
  std::int64_t num_vertices_ = 0;
  std::int64_t num_faces_ = 0;
};

}  // namespace

void read_off(const fs::path& path, std::uintmax_t file_bytes, PolygonSoup& soup) {
  soup.reader = "coverpath ASCII OFF reader";
  std::ifstream in(path, std::ios::binary);
  std::string text(file_bytes, '\0');
  in.read(text.data(), static_cast<std::streamsize>(file_bytes));
  if (static_cast<std::uintmax_t>(in.gcount()) != file_bytes) {
    fail(ErrorKind::kFileUnreadable, path, "could not be read to its end (" + std::to_string(in.gcount()) + " of " +
                                               std::to_string(file_bytes) + " bytes)");
  }
  OffParser(path, text, file_bytes).read(soup);
}

}  // namespace coverpath::detail
