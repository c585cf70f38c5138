#pragma once
//! \file html_report.h
//! report.html: one self-contained page that opens offline in any browser.
//! A plan's page shows the part with its clusters, generators, coverage path
//! and viewpoint rays, the robot animated along its trajectory, the metrics,
//! the stage timings and the segmentation's plots; a Table I page shows the
//! table and the data of the paper's Fig. 3 and 4 as plots. The viewer
//! (web/, with three.js) is bundled into the library at build time; the large
//! arrays travel as base64 little-endian binary. docs/artifacts.md lists the
//! page's data block.

#include "coverpath/io/json.h"
#include "coverpath/pipeline.h"

#include <cstdint>
#include <string>

namespace coverpath {

//! Parts with more faces get a page without the 3D view (browsers cannot
//! hold the data), which says so.
inline constexpr std::int32_t kReportMaxFaces = 4'000'000;

//! The page of a plan run; `report` is the run's report.json.
std::string plan_report_html(const PlanResult& result, const PlanOptions& options, const Json& report);

//! The page of `coverpath bench table1`; `table1` is its table1.json.
std::string table1_report_html(const Json& table1, const std::string& title);

//! The data block of a plan's page, as the viewer reads it (for tests);
//! parts over `max_faces` get `mesh_left_out` instead of the 3D view's data.
Json plan_report_data(const PlanResult& result, const PlanOptions& options, const Json& report,
                      std::int32_t max_faces = kReportMaxFaces);

}  // namespace coverpath
