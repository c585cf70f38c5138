// libFuzzer harness: read_cell_file on a YAML cell file.
//
// The contract checked: a cell file either reads, with every limit it set
// finite and positive, or throws a coverpath::Error naming the problem. Any
// other exception escapes and is a finding. Mesh obstacles the file names are
// read by read_mesh, so paths in the input reach the mesh readers too.

#include "input_file.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/robot/cell.h"

#include <cmath>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const coverpath::fuzz::InputFile file(data, size, ".yaml");
  try {
    const coverpath::CellFile read = coverpath::read_cell_file(file.path());
    const coverpath::Cell& cell = read.cell;
    if (!(cell.speed_scale > 0.0 && cell.speed_scale <= 1.0)) coverpath::fuzz::broken("speed_scale out of (0, 1]");
    if (!(cell.dwell_s >= 0.0) || !std::isfinite(cell.dwell_s)) coverpath::fuzz::broken("dwell_s not finite, >= 0");
    if (!cell.home.allFinite()) coverpath::fuzz::broken("home is not finite");
    for (const coverpath::Setup& setup : cell.setups) {
      if (!setup.rpy_rad.allFinite()) coverpath::fuzz::broken("a setup's rpy is not finite");
    }
  } catch (const coverpath::Error&) {
  }
  return 0;
}
