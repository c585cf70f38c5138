#include "coverpath/core/exceptions.h"
#include "coverpath/tour/coverage_tour.h"

#include <array>
#include <cmath>
#include <stdexcept>

namespace coverpath {

TourStart parse_tour_start(const std::string& text) {
  TourStart start;
  if (text.find(',') == std::string::npos) {
    std::size_t used = 0;
    try {
      start.cluster = std::stoi(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size() || start.cluster < 0) {
      throw OptionError("--start must be a cluster id or a point x,y,z, not '" + text + "'");
    }
    return start;
  }
  std::array<double, 3> xyz{};
  std::size_t at = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = text.find(',', at);
    const std::string part = text.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    try {
      std::size_t used = 0;
      xyz[k] = std::stod(part, &used);
      if (used != part.size() || !std::isfinite(xyz[k])) throw std::invalid_argument(part);
    } catch (const std::exception&) {
      throw OptionError("--start point must be x,y,z in metres, not '" + text + "'");
    }
    if ((k < 2) != (comma != std::string::npos)) throw OptionError("--start point must have three coordinates");
    at = comma + 1;
  }
  start.point = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  return start;
}

}  // namespace coverpath
