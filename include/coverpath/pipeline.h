#pragma once
//! \file pipeline.h
//! The whole flow on one screen. Each stage is a free function in its own
//! folder; this file only strings them together and times them.
//!
//!   mesh file ──read_mesh──▶ TriMesh + MeshReport            (io/)
//!             ──segment_ccvt──▶ clusters, generators          (segment/)
//!             ──coverage tour──▶ geodesic path                (geodesic/, tour/)
//!             ──viewpoints──▶ rays, occlusion                 (view/)
//!             ──robot──▶ IK, collision-free trajectory        (robot/)
//!             ──metrics──▶ coverage, overlap, RSD, report     (metrics/)

#include "coverpath/io/read_mesh.h"
#include "coverpath/metrics/coverage.h"
#include "coverpath/metrics/delivered_coverage.h"
#include "coverpath/robot/robot_plan.h"
#include "coverpath/segment/ccvt.h"
#include "coverpath/tour/coverage_tour.h"
#include "coverpath/view/viewpoints.h"

#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace coverpath {

//! Called with a stage name and the fraction of it done, in [0, 1].
using ProgressFn = std::function<void(std::string_view stage, double fraction)>;

//! The stages, in pipeline order. The mesh is always read; the tour and the
//! viewpoints each need the segmentation, not each other; the robot needs both.
enum class Stage { kMesh, kSegment, kTour, kView, kRobot };

struct PlanOptions {
  ReadOptions read;
  CcvtOptions segment;
  //! Read the clusters from this segmentation.json instead of segmenting.
  std::filesystem::path segmentation_file;
  TourOptions tour;
  ViewOptions view;  //!< standoff_m, cap angle; the nozzle radius comes from `segment`
  Cell cell = default_cell();  //!< the robot cell (read_cell for --cell)
  std::set<Stage> stages = {Stage::kMesh, Stage::kSegment, Stage::kTour, Stage::kView, Stage::kRobot};
  bool runs(Stage stage) const { return stages.contains(stage); }
};

//! Wall time of one stage.
struct StageTiming {
  std::string stage;
  double seconds = 0.0;
};

struct PlanResult {
  LoadedMesh input;
  MeshReport repaired_report;  //!< of the mesh the stages used (equals input.report without --repair)
  std::optional<Segmentation> segmentation;
  std::optional<ClusterGeodesics> geodesics;
  std::optional<CoverageTour> tour;
  std::optional<ViewResult> view;
  std::optional<RobotPlan> robot;
  std::optional<CoverageMetrics> coverage;  //!< with the tour (it needs the patch geodesics)
  std::vector<std::int32_t> coverage_counts; //!< per face, generators within r_c (with `coverage`)
  //! Planned coverage (with the viewpoints): every viewpoint, its planned ray;
  //! per face, the shots that blow it (metrics/delivered_coverage.h).
  std::optional<CoverageMetrics> planned_coverage;
  std::vector<std::int32_t> planned_counts;
  //! Per face, 1 when no nozzle pose within θ0 of its normal has a clear jet
  //! at the standoff (with the view stage; metrics/delivered_coverage.h).
  std::vector<std::uint8_t> unblowable;
  //! Delivered coverage (with the robot): the executed viewpoints, the rays used.
  std::optional<CoverageMetrics> delivered_coverage;
  std::vector<std::int32_t> delivered_counts;
  std::vector<StageTiming> timings;
};

//! Runs the chosen stages on the mesh file (a stage's prerequisites run too).
//! Throws coverpath::Error.
PlanResult run_plan(const std::filesystem::path& mesh_path, const PlanOptions& options = {},
                    const ProgressFn& progress = {});

//! Writes the run's artifacts into `out_dir` (prepared with prepare_output_dir):
//! report.json, and per stage that ran its files: segmentation.json and
//! clusters.ply; path.json and path.ply; viewpoints.json and viewpoints.ply;
//! trajectory.json, trajectory.csv and toolpath.yaml; and report.html, the
//! page that shows them all (docs/artifacts.md).
void write_plan_artifacts(const PlanResult& result, const PlanOptions& options,
                          const std::filesystem::path& out_dir);

}  // namespace coverpath
