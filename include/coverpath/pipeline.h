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

#include "coverpath/core/nozzle.h"
#include "coverpath/geodesic/geodesic_kernel.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/metrics/coverage.h"
#include "coverpath/metrics/delivered_coverage.h"
#include "coverpath/robot/robot_plan.h"
#include "coverpath/segment/ccvt.h"
#include "coverpath/tour/coverage_tour.h"
#include "coverpath/view/fill_in.h"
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

//! How a plan reaches its coverage target (docs/metrics.md).
enum class CoverageMethod {
  kFillIn,  //!< (a) the paper's segmentation, then fill-in viewpoints (view/fill_in.h)
  kShape,   //!< (b) m = 1.3·A/σe round (l2n) clusters that do not straddle sharp edges, then fill-in for the rest
};
//! kShape's clusters per nozzle disc: the covering's 2π/(3√3) ≈ 1.209 and some slack.
inline constexpr double kShapeClustersPerDisc = 1.3;
const char* to_string(CoverageMethod method);
//! Parses "fill-in" or "shape"; throws OptionError otherwise.
CoverageMethod parse_coverage_method(const std::string& text);

//! `base` with the segmentation options `method` asks for: kShape, k = 1.3
//! clusters per nozzle disc, the l2n metric and feature angle θ0; kFillIn,
//! the paper's k = 1, l1n and no feature angle.
CcvtOptions segment_options_for(CoverageMethod method, CcvtOptions base = {});

struct PlanOptions {
  //! The one nozzle every stage plans for: run_plan sets the segmentation's
  //! r_c and θ0, the view's r_c and r_s, and coverage's from it (and refuses
  //! those stage fields when they were set apart from it).
  Nozzle nozzle;
  ReadOptions read;
  CcvtOptions segment = segment_options_for(CoverageMethod::kShape);  //!< the default method's
  //! Planned coverage plus unblowable area to reach (%), with the view stage:
  //! fill-in viewpoints are added until it is met. 0: none (--paper).
  double coverage_target_pct = 99.5;
  FillInOptions fill_in;  //!< spacing and rounds; target and nozzle are set from the rest
  //! Read the clusters from this segmentation.json instead of segmenting.
  std::filesystem::path segmentation_file;
  TourOptions tour;
  //! The tour's exact geodesics; empty: coverpath's own kernel.
  GeodesicKernelFactory geodesic_kernel = {};
  ViewOptions view;  //!< the cap angle and jet visibility; r_c and r_s come from `nozzle`
  Cell cell = default_cell();  //!< the robot cell (read_cell_file for --cell)
  RobotOptions robot;          //!< the robot stage's planner settings (a cell file may set them); part_closed comes from the mesh
  //! Plan a part larger across than the arm reaches (arm_reach_warning)
  //! instead of refusing it: what the arm reaches is planned, with a warning.
  bool beyond_reach = false;
  //! The most work the robot stage may face before the job is refused, in
  //! ray poses (WorkEstimate); --max-work raises it.
  double max_work = 2e7;
  std::set<Stage> stages = {Stage::kMesh, Stage::kSegment, Stage::kTour, Stage::kView, Stage::kRobot};
  bool runs(Stage stage) const { return stages.contains(stage); }
};

//! options.segment = segment_options_for(method, options.segment).
void use_coverage_method(PlanOptions& options, CoverageMethod method);

//! The paper's method exactly: m = A/σe, no feature edges, no fill-in.
void use_paper_method(PlanOptions& options);

//! Wall time of one stage, the process's CPU time in it (every thread) and
//! its peak resident memory by its end.
struct StageTiming {
  std::string stage;
  double seconds = 0.0;
  double cpu_seconds = 0.0;
  double peak_rss_mb = 0.0;
};

//! What the robot stage may have to evaluate at worst, known before any
//! stage runs: every viewpoint's every candidate ray in every rotation in
//! every setup candidate is one inverse kinematics and its collision checks
//! (a ray pose), at worst: the cheap tests skip most. The Bunny's demo plan
//! (`setups: auto`) weighs 0.54 million and its robot stage takes 3 s.
struct WorkEstimate {
  std::int64_t viewpoints = 0;       //!< the clusters the segmentation will make (before the fill-in)
  std::int32_t candidate_rays = 0;   //!< N_c per viewpoint
  std::int32_t rotations = 0;        //!< per ray: 1 with free_roll, else rotation_steps
  std::int32_t setup_candidates = 0; //!< setups weighed (`auto`: the cell's own and every resting pose and turn)
  double ray_poses = 0.0;            //!< the product
};

//! The estimate for `mesh` planned with `options` (through the robot stage).
WorkEstimate estimate_work(const TriMesh& mesh, const PlanOptions& options);

struct PlanResult {
  LoadedMesh input;
  MeshReport repaired_report;  //!< of the mesh the stages used (equals input.report without --repair)
  //! The clusters the stages used: the CCVT's, then one per fill-in shot.
  std::optional<Segmentation> segmentation;
  //! The clusters' aims moved into the gaps before the fill-in (with a
  //! coverage target and the view stage).
  std::optional<AimMoves> aim_moves;
  //! The fill-in viewpoints (with a coverage target and the view stage).
  std::optional<FillInResult> fill_in;
  std::int32_t ccvt_clusters = 0;  //!< clusters before the fill-in
  //! After the fill-in and the redundant ones: the shots moved and left out
  //! for the same target (view/fill_in.h tighten_shots).
  std::optional<Tightening> tightening;
  //! Viewpoints (clusters, CCVT's or fill-in's) left out after the fill-in
  //! as redundant: the others blow what they blew, up to the target (with
  //! those tightening left out).
  std::int32_t redundant_viewpoints = 0;
  //! Clusters turned to their generator face's clear jet before the fill-in
  //! (turn_to_clear_jets).
  std::int32_t turned_to_clear_jets = 0;
  //! Per generator, its exact geodesic disc of radius r_c: what coverage,
  //! planned and delivered coverage are measured on (with the tour or view).
  std::optional<GeodesicDiscs> discs;
  std::optional<ClusterGeodesics> geodesics;  //!< with the tour: between adjacent generators
  std::optional<CoverageTour> tour;
  std::optional<ViewResult> view;
  std::optional<RobotPlan> robot;
  std::optional<CoverageMetrics> coverage;  //!< with the tour or the view (on `discs`)
  std::vector<std::int32_t> coverage_counts; //!< per face, generators within r_c (with `coverage`)
  //! Planned coverage (with the viewpoints): every viewpoint, its planned ray;
  //! per face, the shots that blow it (metrics/delivered_coverage.h).
  std::optional<CoverageMetrics> planned_coverage;
  std::vector<std::int32_t> planned_counts;
  //! Per face, 1 when no nozzle pose within θ0 of its normal has a clear jet
  //! at the standoff (with the view stage; metrics/delivered_coverage.h).
  std::vector<std::uint8_t> unblowable;
  //! Per face, a jet that reaches it (the longest standoff that is clear,
  //! then the direction nearest the normal sampled; zero where unblowable;
  //! with the view stage). Fill-in shots aim along it where the normal's jet
  //! is blocked.
  std::vector<ClearJet> clear_jets;
  //! Delivered coverage (with the robot): the executed viewpoints, the rays used.
  std::optional<CoverageMetrics> delivered_coverage;
  std::vector<std::int32_t> delivered_counts;
  std::optional<WorkEstimate> work;  //!< with the robot stage: what preflight weighed
  std::vector<StageTiming> timings;
  double cpu_mark_s = 0.0;  //!< the process's CPU time when the last stage was recorded
};

//! The area share (%) the planned viewpoints blow or that no nozzle pose can
//! blow (unblowable): what the coverage target is measured on. 0 without the
//! view stage.
double planned_or_unblowable_pct(const PlanResult& result);

//! The unblowable faces' share, by area (coverage_pct) and by count
//! (coverage_faces_pct), as any coverage share. Zero without the view stage.
CoverageMetrics unblowable_share(const PlanResult& result);

//! Runs the chosen stages on the mesh file (a stage's prerequisites run too).
//! Throws coverpath::Error.
PlanResult run_plan(const std::filesystem::path& mesh_path, const PlanOptions& options = {},
                    const ProgressFn& progress = {});
//! The same on a mesh already read (or built in memory): `input` as
//! read_mesh returns it, read with `options.read` (its units and repair are
//! then the artifacts' account of it; read_mesh's time counts as 0).
PlanResult run_plan(LoadedMesh input, const PlanOptions& options, const ProgressFn& progress = {});

//! Refuses (RefusedError) a job that cannot make sense, in well under a
//! second: a part whose units were guessed as metres and that is then far
//! coarser than the nozzle (more than two footprints per face, when the
//! cluster count comes from the nozzle; given units plan it), and with the
//! robot stage a part larger across than the arm reaches (unless
//! `beyond_reach`) and a job whose WorkEstimate exceeds `max_work`. Returns
//! the estimate when the robot stage runs. run_plan calls it after reading
//! the mesh.
std::optional<WorkEstimate> preflight(const LoadedMesh& input, const PlanOptions& options);

//! The run's artifacts as file name and bytes, in the order
//! write_plan_artifacts writes them (report.html, then report.json, last).
std::vector<std::pair<std::string, std::string>> plan_artifacts(const PlanResult& result,
                                                                const PlanOptions& options);

//! Writes the run's artifacts into `out_dir` (prepared with prepare_output_dir):
//! report.json, and per stage that ran its files: segmentation.json and
//! clusters.ply; path.json and path.ply; viewpoints.json and viewpoints.ply;
//! trajectory.json, trajectory.csv and toolpath.yaml; and report.html, the
//! page that shows them all (docs/artifacts.md).
void write_plan_artifacts(const PlanResult& result, const PlanOptions& options,
                          const std::filesystem::path& out_dir);

}  // namespace coverpath
