// libFuzzer harness: parse_tour_start, the `--start` option's parser.
//
// The contract checked: the text is refused with an OptionError, or it gives
// exactly one of a cluster id >= 0 or a finite point.

#include "input_file.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/tour/coverage_tour.h"

#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const coverpath::TourStart start = coverpath::parse_tour_start(text);
    if ((start.cluster >= 0) == start.point.has_value()) coverpath::fuzz::broken("not exactly one of cluster, point");
    if (start.point && !start.point->allFinite()) coverpath::fuzz::broken("the point is not finite");
  } catch (const coverpath::OptionError&) {
  }
  return 0;
}
