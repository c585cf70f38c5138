#pragma once
//! \file view_io.h
//! The view artifacts: viewpoints.json and viewpoints.ply (docs/artifacts.md).

#include "coverpath/io/json.h"
#include "coverpath/view/viewpoints.h"

#include <string>

namespace coverpath {

//! viewpoints.json: run-wide parameters, the unit candidate set, counts and
//! one entry per viewpoint (in the part's frame, metres).
Json viewpoints_to_json(const ViewResult& view, const ViewOptions& options);

//! viewpoints.ply: per viewpoint two vertices (nozzle tip, surface point) and
//! the edge between them; vertex properties `cluster` and `status`
//! (0 clear, 1 corrected, 2 occluded) and a colour by status.
std::string viewpoints_ply(const ViewResult& view);

}  // namespace coverpath
