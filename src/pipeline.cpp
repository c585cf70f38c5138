#include "coverpath/pipeline.h"

#include <sys/resource.h>
#include <time.h>

#include "coverpath/core/exceptions.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/io/json.h"
#include "coverpath/report/html_report.h"
#include "coverpath/segment/segmentation_io.h"
#include "coverpath/tour/tour_io.h"
#include "coverpath/view/candidate_rays.h"
#include "coverpath/robot/robot_io.h"
#include "coverpath/view/view_io.h"
#include "coverpath/version.h"

#include <tbb/parallel_invoke.h>

#include <chrono>
#include <cmath>
#include <numbers>

namespace coverpath {
namespace {

class Stopwatch {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Mesh face -> file face, for artifacts indexed like the file; empty when the
// mesh is the file (no --repair).
std::span<const std::int32_t> file_faces(const LoadedMesh& input, const PlanOptions& options) {
  return options.read.repair ? std::span<const std::int32_t>(input.original_face) : std::span<const std::int32_t>();
}

// Each stage's options with the run's one nozzle.
CcvtOptions segment_options(const PlanOptions& options) {
  CcvtOptions segment = options.segment;
  segment.nozzle_radius_m = options.nozzle.radius_m;
  segment.unreach_angle_rad = options.nozzle.max_angle_rad;
  return segment;
}

ViewOptions view_options(const PlanOptions& options) {
  ViewOptions view = options.view;
  view.nozzle_radius_m = options.nozzle.radius_m;
  view.standoff_m = options.nozzle.standoff_m;
  return view;
}

// A stage field set apart from the nozzle would be overridden: refused.
void check_one_nozzle(const PlanOptions& o) {
  auto same = [](double stage, double nozzle, double stage_default) { return stage == nozzle || stage == stage_default; };
  if (!same(o.segment.nozzle_radius_m, o.nozzle.radius_m, Nozzle::kDefaultRadius) ||
      !same(o.view.nozzle_radius_m, o.nozzle.radius_m, Nozzle::kDefaultRadius) ||
      !same(o.view.standoff_m, o.nozzle.standoff_m, Nozzle::kDefaultStandoff) ||
      !same(o.segment.unreach_angle_rad, o.nozzle.max_angle_rad, Nozzle::kDefaultMaxAngle)) {
    throw OptionError("run_plan takes the nozzle from PlanOptions::nozzle: set its radius, standoff and angle there, "
                      "not in the segment or view options");
  }
  if (!(o.nozzle.radius_m > 0.0) || !(o.nozzle.standoff_m > 0.0) || !(o.nozzle.max_angle_rad > 0.0) ||
      !(o.nozzle.max_angle_rad < std::numbers::pi / 2) || !(o.nozzle.min_standoff_m > 0.0) ||
      !std::isfinite(o.nozzle.radius_m + o.nozzle.standoff_m + o.nozzle.min_standoff_m)) {
    throw OptionError("the nozzle needs a positive radius, standoff and shortest standoff, and an angle in (0, pi/2)");
  }
}

// The numbers that say how good the plan is, in one place (docs/metrics.md).
Json summary_metrics(const PlanResult& result, const PlanOptions& options) {
  Json m = Json::object();
  if (result.coverage) {
    const CoverageMetrics& c = *result.coverage;
    m["coverage_pct"] = c.coverage_pct;
    m["overlap_pct"] = c.overlap_pct;
    m["coverage_faces_pct"] = c.coverage_faces_pct;
    m["overlap_faces_pct"] = c.overlap_faces_pct;
  }
  auto add = [&m](const std::string& prefix, const std::optional<CoverageMetrics>& c) {
    if (!c) return;
    m[prefix + "_coverage_pct"] = c->coverage_pct;
    m[prefix + "_overlap_pct"] = c->overlap_pct;
    m[prefix + "_coverage_faces_pct"] = c->coverage_faces_pct;
    m[prefix + "_overlap_faces_pct"] = c->overlap_faces_pct;
  };
  add("planned", result.planned_coverage);
  if (!result.unblowable.empty()) {
    const CoverageMetrics u = unblowable_share(result);
    m["unblowable_pct"] = u.coverage_pct;
    m["unblowable_faces_pct"] = u.coverage_faces_pct;
  }
  const double done_pct = planned_or_unblowable_pct(result);
  if (!result.unblowable.empty()) m["planned_or_unblowable_pct"] = done_pct;
  if (result.fill_in) {
    m["coverage_target_pct"] = options.coverage_target_pct;
    m["coverage_target_met"] = done_pct >= options.coverage_target_pct;
    m["fill_in_viewpoints"] = result.fill_in->shots.size();
    m["redundant_viewpoints"] = result.redundant_viewpoints;
  }
  add("delivered", result.delivered_coverage);
  if (result.segmentation) {
    const SegmentationMetrics& s = result.segmentation->metrics;
    m["rsd_pct"] = s.rsd_pct;
    m["f_unreach_pct"] = s.f_unreach_pct;
    m["f_unreach_area_pct"] = s.f_unreach_area_pct;
    m["viewpoints"] = result.segmentation->clusters.size();
    // The hexagonal covering's 2π/(3√3) discs per disc area (docs/metrics.md).
    if (options.nozzle.footprint_m2() > 0.0) {
      const double bound = std::ceil(options.nozzle.covering_bound(result.input.mesh.total_area()));
      m["covering_bound_viewpoints"] = static_cast<std::int64_t>(bound);
      m["viewpoints_over_covering_bound"] = static_cast<double>(result.segmentation->clusters.size()) / bound;
    }
  }
  if (result.tour) {
    m["tour_length_m"] = result.tour->length_m;
    m["tour_gap_pct"] = result.tour->gap_pct;
  }
  if (result.view) {
    if (!result.view->face_seen.empty()) {  // not with --no-jet-visibility
      m["jet_visibility_mean"] = result.view->jet_visibility_mean;
      m["jet_visibility_min"] = result.view->jet_visibility_min;
    }
    m["occluded_viewpoints"] = result.view->occluded;
  }
  if (result.robot) {
    m["robot_reachable"] = result.robot->reachable;
    m["robot_corrected"] = result.robot->corrected;
    m["robot_unrecoverable"] = result.robot->unrecoverable;
    m["execution_s"] = result.robot->execution_s;
  }
  return m;
}

// Conditions (1)–(3) of delivered coverage with the run's nozzle: its r_c, the
// segmentation's θ0 and a start off the surface as the view stage's.
DeliveryOptions delivery_options(const PlanOptions& options, const TriMesh& mesh) {
  return {.radius_m = options.nozzle.radius_m,
          .max_angle_rad = options.nozzle.max_angle_rad,
          .offset_m = options.view.surface_offset_rel * mesh.diagonal()};
}

// The process's CPU time (every thread) and its peak resident memory so far.
double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

// A stage that runs twice (before and after the fill-in) sums its times. Its
// CPU time is what the process spent since the stage recorded before it ended.
void add_timing(PlanResult& result, const std::string& stage, double seconds) {
  const double cpu = process_cpu_seconds(), spent = cpu - result.cpu_mark_s;
  result.cpu_mark_s = cpu;
  for (StageTiming& t : result.timings) {
    if (t.stage == stage) {
      t.seconds += seconds;
      t.cpu_seconds += spent;
      t.peak_rss_mb = peak_rss_mb();
      return;
    }
  }
  result.timings.push_back({stage, seconds, spent, peak_rss_mb()});
}

void report_progress(const ProgressFn& progress, std::string_view stage, double fraction) {
  if (progress) progress(stage, fraction);
}

}  // namespace

double planned_or_unblowable_pct(const PlanResult& result) {
  if (result.planned_counts.empty() || result.unblowable.size() != result.planned_counts.size()) return 0.0;
  std::vector<std::int32_t> done(result.planned_counts.size());
  for (std::size_t f = 0; f < done.size(); ++f) done[f] = result.planned_counts[f] > 0 || result.unblowable[f];
  return coverage_metrics(result.input.mesh, done, 0).coverage_pct;
}

CoverageMetrics unblowable_share(const PlanResult& result) {
  if (result.unblowable.empty()) return {};
  const std::vector<std::int32_t> flagged(result.unblowable.begin(), result.unblowable.end());
  return coverage_metrics(result.input.mesh, flagged, 0);
}

const char* to_string(CoverageMethod method) {
  switch (method) {
    case CoverageMethod::kFillIn: return "fill-in";
    case CoverageMethod::kShape: return "shape";
  }
  return "?";
}

CoverageMethod parse_coverage_method(const std::string& text) {
  if (text == "fill-in") return CoverageMethod::kFillIn;
  if (text == "shape") return CoverageMethod::kShape;
  throw OptionError("--coverage-method must be fill-in or shape, not '" + text + "'");
}

CcvtOptions segment_options_for(CoverageMethod method, CcvtOptions base) {
  if (method == CoverageMethod::kShape) {
    // Cells of area σe/1.3 have, when hexagonal, a circumradius of 0.96 r_c:
    // some slack for the CCVT's irregular cells over the covering's 1.209.
    // The l2 distance gives rounder cells than the paper's l1.
    base.clusters_per_disc = kShapeClustersPerDisc;
    base.metric = CcvtMetric::kL2n;
    base.feature_angle_rad = base.unreach_angle_rad;
  } else {
    base.clusters_per_disc = 1.0;
    base.metric = CcvtMetric::kL1n;
    base.feature_angle_rad = 0.0;
  }
  return base;
}

void use_coverage_method(PlanOptions& options, CoverageMethod method) {
  options.segment = segment_options_for(method, options.segment);
}

void use_paper_method(PlanOptions& options) {
  use_coverage_method(options, CoverageMethod::kFillIn);
  options.coverage_target_pct = 0.0;
}

WorkEstimate estimate_work(const TriMesh& mesh, const PlanOptions& options) {
  WorkEstimate work;
  const CcvtOptions segment = segment_options(options);
  work.viewpoints = segment.num_clusters > 0
                        ? segment.num_clusters
                        : clusters_for_nozzle(segment.clusters_per_disc * mesh.total_area(), segment.nozzle_radius_m);
  // One face holds at most one cluster.
  work.viewpoints = std::min<std::int64_t>(work.viewpoints, mesh.num_faces());
  const ViewOptions view = view_options(options);
  work.candidate_rays = static_cast<std::int32_t>(
      candidate_rays({.standoff_m = view.standoff_m, .nozzle_radius_m = view.nozzle_radius_m,
                      .cap_angle_rad = view.cap_angle_rad})
          .centres.size());
  work.rotations = options.robot.free_roll ? 1 : options.robot.rotation_steps;
  const SetupSearch& search = options.cell.setup_search;
  work.setup_candidates = search.enabled ? 1 + search.resting_poses * search.turns
                                         : std::max<std::int32_t>(1, static_cast<std::int32_t>(options.cell.setups.size()));
  work.ray_poses = static_cast<double>(work.viewpoints) * work.candidate_rays * work.rotations * work.setup_candidates;
  return work;
}

std::optional<WorkEstimate> preflight(const LoadedMesh& input, const PlanOptions& options) {
  const TriMesh& mesh = input.mesh;
  const std::string name = input.path.string();
  // A part whose units were guessed as metres and that is then far coarser
  // than the nozzle (more than two footprints per face): most often a
  // unit-less export of a part drawn in mm, which would ask for thousands of
  // clusters the faces cannot hold. Given units (--units m) plan it anyway,
  // one cluster per face.
  if (options.read.units == Units::kAuto && input.units == Units::kMetres && options.segmentation_file.empty() &&
      options.segment.num_clusters == 0 && !options.stages.empty() && *options.stages.rbegin() != Stage::kMesh) {
    const CcvtOptions segment = segment_options(options);
    const std::int32_t wanted =
        clusters_for_nozzle(segment.clusters_per_disc * mesh.total_area(), segment.nozzle_radius_m);
    if (wanted > 2 * static_cast<std::int64_t>(mesh.num_faces())) {
      char text[700];
      std::snprintf(text, sizeof text,
                    "%s: read as metres (%s), the part is %.3g m across and has %d faces for %d nozzle footprints "
                    "of radius %.3g mm: far coarser than the nozzle, so no plan can follow it. If it was drawn in "
                    "millimetres, pass --units mm; to plan it in metres anyway, one cluster per face, pass "
                    "--units m; or remesh it finer",
                    name.c_str(), input.units_reason.c_str(), mesh.diagonal(), mesh.num_faces(), wanted,
                    1e3 * segment.nozzle_radius_m);
      throw RefusedError(text);
    }
  }
  // A part larger across than the arm reaches: much of it stays out of reach
  // in every pose, and the searches for what is left take minutes.
  if (options.runs(Stage::kRobot) && !options.beyond_reach) {
    if (const std::string w = arm_reach_warning(mesh, options.cell); !w.empty()) {
      throw RefusedError(name + ": " + w + "; or pass --beyond-reach to plan what the arm reaches");
    }
  }
  if (!options.runs(Stage::kRobot)) return std::nullopt;
  // A job whose robot stage would run for hours: said now, not after them.
  const WorkEstimate work = estimate_work(mesh, options);
  if (work.ray_poses > options.max_work) {
    char text[900];
    std::snprintf(text, sizeof text,
                  "%s: the robot stage may have to weigh %.3g ray poses (%lld viewpoints x %d candidate rays x %d "
                  "rotations x %d setup candidates), more than the budget of %.3g (the Bunny's demo plan weighs 0.54 "
                  "million). Check --units (%s); use fewer setup candidates ('setup_search' in the cell file), "
                  "'free_roll: true' or fewer --clusters; or raise the budget with --max-work %.3g",
                  name.c_str(), work.ray_poses, static_cast<long long>(work.viewpoints), work.candidate_rays,
                  work.rotations, work.setup_candidates, options.max_work, input.units_reason.c_str(),
                  std::ceil(work.ray_poses * 1.01));
    throw RefusedError(text);
  }
  return work;
}

namespace {

PlanResult run_stages(PlanResult result, const PlanOptions& options, const ProgressFn& progress);

}  // namespace

PlanResult run_plan(const std::filesystem::path& mesh_path, const PlanOptions& options,
                    const ProgressFn& progress) {
  PlanResult result;
  result.cpu_mark_s = process_cpu_seconds();
  check_one_nozzle(options);
  if (options.runs(Stage::kView)) check_view_options(view_options(options));
  {
    report_progress(progress, "read mesh", 0.0);
    Stopwatch watch;
    result.input = read_mesh(mesh_path, options.read);
    add_timing(result, "read_mesh", watch.seconds());
    report_progress(progress, "read mesh", 1.0);
  }
  return run_stages(std::move(result), options, progress);
}

PlanResult run_plan(LoadedMesh input, const PlanOptions& options, const ProgressFn& progress) {
  PlanResult result;
  result.cpu_mark_s = process_cpu_seconds();
  check_one_nozzle(options);
  if (options.runs(Stage::kView)) check_view_options(view_options(options));
  result.input = std::move(input);
  add_timing(result, "read_mesh", 0.0);
  return run_stages(std::move(result), options, progress);
}

namespace {

PlanResult run_stages(PlanResult result, const PlanOptions& options, const ProgressFn& progress) {
  result.repaired_report = options.read.repair ? analyze_mesh(result.input.mesh) : result.input.report;
  // Jobs that cannot make sense are refused before the expensive stages,
  // each in well under a second.
  result.work = preflight(result.input, options);
  // A cell the part does not fit is refused before the expensive stages.
  RobotOptions robot_options = options.robot;
  robot_options.part_closed = result.repaired_report.closed;
  if (options.runs(Stage::kRobot)) check_cell(result.input.mesh, options.cell, robot_options);
  const bool robot = options.runs(Stage::kRobot);
  const bool tour = robot || options.runs(Stage::kTour), view = robot || options.runs(Stage::kView);
  std::optional<RayCaster> caster;  // the part, for the coverage that the jets deliver
  std::optional<CandidateRays> candidates;  // the view stage's, for its options
  double bvh_seconds = 0.0, candidates_seconds = 0.0;  // building the two (once)
  const DeliveryOptions delivery = delivery_options(options, result.input.mesh);
  if (options.runs(Stage::kSegment) || tour || view) {
    report_progress(progress, "segment", 0.0);
    Stopwatch watch;
    if (options.segmentation_file.empty()) {
      CcvtOptions segment = segment_options(options);
      if (progress) segment.on_progress = [&](double f) { progress("segment", f); };
      result.segmentation = segment_ccvt(result.input.mesh, segment);
    } else {
      result.segmentation = segmentation_from_json(options.segmentation_file, result.input.mesh,
                                                   file_faces(result.input, options), result.input.report.num_faces);
      Segmentation& seg = *result.segmentation;
      seg.metrics = segmentation_metrics(result.input.mesh, seg.face_cluster, seg.clusters, options.nozzle.footprint_m2(),
                                         options.nozzle.max_angle_rad);
    }
    add_timing(result, "segment", watch.seconds());
    result.ccvt_clusters = static_cast<std::int32_t>(result.segmentation->clusters.size());
    report_progress(progress, "segment", 1.0);
  }
  // Coverage is measured on each generator's exact geodesic disc of radius
  // r_c, which the view stage needs as much as the tour does.
  const double r_c = options.nozzle.radius_m;
  // The discs of the clusters from `from` on: measured, or (fill-in shots)
  // those the fill-in measured already.
  // Coverage (within r_c of a generator) on the discs as they are now.
  auto measure_coverage = [&] {
    result.coverage_counts = coverage_counts(result.input.mesh.num_faces(), result.discs->faces,
                                             result.discs->distances, r_c);
    result.coverage = coverage_metrics(result.input.mesh, result.coverage_counts,
                                       static_cast<std::int64_t>(result.segmentation->clusters.size()));
  };
  auto add_discs = [&](std::size_t from, const std::vector<FillInShot>* known) {
    report_progress(progress, "coverage discs", 0.0);
    Stopwatch watch;
    GeodesicDiscs more;
    if (known != nullptr) {
      for (const FillInShot& shot : *known) {
        more.faces.push_back(shot.disc->faces);
        more.distances.push_back(shot.disc->distances);
      }
    } else {
      std::vector<SurfacePoint> points;
      std::vector<double> radii;  // r_c, or smaller for a fill-in shot closer than r_s
      for (std::size_t c = from; c < result.segmentation->clusters.size(); ++c) {
        const Cluster& cluster = result.segmentation->clusters[c];
        points.push_back({cluster.generator_face, cluster.generator_barycentric});
        radii.push_back(cluster.standoff_m > 0.0 ? options.nozzle.radius_at(cluster.standoff_m) : r_c);
      }
      more = geodesic_discs(result.input.mesh, points, radii);
    }
    if (!result.discs) result.discs.emplace();
    append(*result.discs, std::move(more));
    measure_coverage();
    add_timing(result, "coverage_discs", watch.seconds());
    report_progress(progress, "coverage discs", 1.0);
  };
  // The planned viewpoints' shots, in the view's order.
  auto planned_shots = [&] {
    std::vector<Shot> shots;
    for (const Viewpoint& v : result.view->viewpoints) shots.push_back({v.cluster, v.position, v.direction});
    return shots;
  };
  auto measure_view = [&] {
    report_progress(progress, "viewpoints", 0.0);
    Stopwatch watch;
    // The BVH and the candidate set are built once, at the same time, and
    // serve every later measure (and the robot stage).
    const ViewOptions view = view_options(options);
    if (!caster) {
      tbb::parallel_invoke(
          [&] {
            Stopwatch bvh_watch;
            caster.emplace(result.input.mesh);
            bvh_seconds = bvh_watch.seconds();
          },
          [&] {
            Stopwatch candidates_watch;
            candidates = candidate_rays_for(view);
            candidates_seconds = candidates_watch.seconds();
          });
    }
    ViewResult measured = plan_viewpoints(result.input.mesh, *result.segmentation, view, *caster, &*candidates);
    measured.seconds_bvh = bvh_seconds;
    measured.seconds_candidates = candidates_seconds;
    result.view = std::move(measured);
    add_timing(result, "viewpoints", watch.seconds());
    report_progress(progress, "viewpoints", 1.0);
    Stopwatch planned_watch;
    const std::vector<Shot> shots = planned_shots();
    result.planned_counts = delivered_counts(result.input.mesh, *caster, result.discs->faces,
                                             result.discs->distances, shots, delivery);
    result.planned_coverage = coverage_metrics(result.input.mesh, result.planned_counts,
                                               static_cast<std::int64_t>(shots.size()));
    add_timing(result, "planned_coverage", planned_watch.seconds());
  };
  if (tour || view) add_discs(0, nullptr);
  if (view) {
    measure_view();
    // The faces no pose can blow depend on the part alone: found once.
    Stopwatch unblowable_watch;
    result.unblowable = unblowable_faces(result.input.mesh, *caster,
                                         cap_directions(delivery.max_angle_rad, kUnblowableDirections),
                                         options.nozzle.standoffs(), delivery.max_angle_rad, delivery.offset_m,
                                         &result.clear_jets);
    add_timing(result, "planned_coverage", unblowable_watch.seconds());
    if (options.coverage_target_pct > 0.0) {
      report_progress(progress, "fill-in", 0.0);
      const TriMesh& mesh = result.input.mesh;
      std::vector<std::uint8_t> blown(result.planned_counts.size()), no_aim(blown.size(), 0);
      FillInOptions fill = options.fill_in;
      // Aimed a little above the target when redundant shots go afterwards:
      // the extra shots make more of the earlier ones redundant.
      fill.target_pct = std::min(100.0, options.coverage_target_pct +
                                            (options.fill_in.drop_redundant ? options.fill_in.overshoot_pct : 0.0));
      fill.radius_m = delivery.radius_m;
      fill.max_angle_rad = delivery.max_angle_rad;
      fill.standoff_m = options.nozzle.standoff_m;
      fill.offset_m = delivery.offset_m;
      double fill_seconds = 0.0;  // the moves and the fill-in runs, not the view re-runs between them
      auto fill_in = [&] {
        for (std::size_t f = 0; f < blown.size(); ++f) blown[f] = result.planned_counts[f] > 0 ? 1 : 0;
        std::fill(no_aim.begin(), no_aim.end(), 0);
        for (const Cluster& c : result.segmentation->clusters) no_aim[static_cast<std::size_t>(c.generator_face)] = 1;
        FillInResult r = choose_fill_in(mesh, *caster, result.view->candidates, blown, result.unblowable, no_aim, fill,
                                        result.clear_jets);
        fill_seconds += r.seconds;
        return r;
      };
      // First the clusters' own aims, moved into the gaps they leave; kept
      // when the fill-in then takes fewer shots than without the moves.
      struct State {
        Segmentation segmentation;
        GeodesicDiscs discs;
        ViewResult view;
        std::vector<std::int32_t> coverage_counts, planned_counts;
        CoverageMetrics coverage, planned_coverage;
      };
      auto save = [&] {
        return State{*result.segmentation, *result.discs, *result.view, result.coverage_counts, result.planned_counts,
                     *result.coverage, *result.planned_coverage};
      };
      auto restore = [&](State& s) {
        result.segmentation = std::move(s.segmentation);
        result.discs = std::move(s.discs);
        result.view = std::move(s.view);
        result.coverage_counts = std::move(s.coverage_counts);
        result.planned_counts = std::move(s.planned_counts);
        result.coverage = s.coverage;
        result.planned_coverage = s.planned_coverage;
      };
      // The discs of the clusters drop_clusters kept (new_id as it gave it).
      auto keep_discs = [&](const std::vector<std::int32_t>& new_id) {
        GeodesicDiscs kept;
        for (std::size_t c = 0; c < new_id.size(); ++c) {
          if (new_id[c] < 0) continue;
          kept.faces.push_back(std::move(result.discs->faces[c]));
          kept.distances.push_back(std::move(result.discs->distances[c]));
        }
        result.discs = std::move(kept);
      };
      // Shots that leave their own generator face open (their ray blocked or
      // corrected away) turn to its clear jet where that blows more.
      {
        Stopwatch turn_watch;
        result.turned_to_clear_jets = turn_to_clear_jets(mesh, *caster, *result.segmentation, result.view->viewpoints,
                                                         *result.discs, result.unblowable, result.clear_jets, fill);
        fill_seconds += turn_watch.seconds();
        if (result.turned_to_clear_jets > 0) {
          measure_coverage();
          measure_view();
        }
      }
      State fixed = save();
      result.aim_moves = move_aims_into_gaps(mesh, *caster, *result.segmentation, result.view->viewpoints,
                                             *result.discs, result.unblowable, fill, fill.move_passes);
      fill_seconds += result.aim_moves->seconds;
      if (result.aim_moves->moved > 0) {
        measure_coverage();
        measure_view();
        FillInResult moved = fill_in();
        State after{std::move(*result.segmentation), std::move(*result.discs), std::move(*result.view),
                    std::move(result.coverage_counts), std::move(result.planned_counts), *result.coverage,
                    *result.planned_coverage};
        restore(fixed);
        FillInResult without = fill_in();
        if (without.shots.size() < moved.shots.size()) {
          result.aim_moves->kept = false;
          result.fill_in = std::move(without);
        } else {
          restore(after);
          result.fill_in = std::move(moved);
        }
      } else {
        result.fill_in = fill_in();
      }
      add_timing(result, "fill_in", fill_seconds);
      report_progress(progress, "fill-in", 1.0);
      if (!result.fill_in->shots.empty()) {
        const std::size_t before = result.segmentation->clusters.size();
        result.segmentation = with_fill_in(mesh, std::move(*result.segmentation), *result.fill_in);
        add_discs(before, &result.fill_in->shots);
        measure_view();
      }
      // Greedy cover leaves shots that later ones made redundant: left out,
      // the least needed first, while the target holds. Their faces join a
      // neighbouring cluster; the others' shots do not change.
      if (options.fill_in.drop_redundant) {
        Stopwatch drop_watch;
        const std::vector<Shot> shots = planned_shots();
        const std::vector<std::vector<std::int32_t>> per_shot =
            delivered_faces(mesh, *caster, result.discs->faces, result.discs->distances, shots, delivery);
        std::vector<std::vector<std::int32_t>> blown(result.segmentation->clusters.size());
        for (std::size_t s = 0; s < shots.size(); ++s) blown[static_cast<std::size_t>(shots[s].cluster)] = per_shot[s];
        const std::vector<std::int32_t> drop =
            redundant_viewpoints(mesh, blown, result.unblowable, options.coverage_target_pct);
        std::vector<std::int32_t> new_id;
        if (!drop.empty()) result.redundant_viewpoints = drop_clusters(mesh, *result.segmentation, drop, new_id);
        if (result.redundant_viewpoints > 0) {
          keep_discs(new_id);
          measure_coverage();
        }
        add_timing(result, "fill_in", drop_watch.seconds());
        if (result.redundant_viewpoints > 0) measure_view();
      }
      // Then fewer shots for the same target: the weakest left out on trial
      // while the others move (and turn) into what they blew. A plan short of
      // its target has nothing to leave out.
      if (options.fill_in.drop_redundant && options.fill_in.tighten_rounds > 0 &&
          result.view->viewpoints.size() >= static_cast<std::size_t>(std::max(1, options.fill_in.tighten_min_viewpoints)) &&
          planned_or_unblowable_pct(result) >= options.coverage_target_pct) {
        Stopwatch tighten_watch;
        const double before_pct = planned_or_unblowable_pct(result);
        State before = save();
        Tightening t = tighten_shots(mesh, *caster, *result.segmentation, result.view->viewpoints, *result.discs,
                                     result.unblowable, fill, options.coverage_target_pct, options.fill_in.tighten_rounds);
        std::vector<std::int32_t> new_id;
        const std::int32_t dropped = t.dropped.empty() ? 0 : drop_clusters(mesh, *result.segmentation, t.dropped, new_id);
        if (dropped > 0) keep_discs(new_id);
        if (t.moved > 0 || dropped > 0) {
          measure_coverage();
          measure_view();
        }
        // The view stage measures what the moves were priced on; should it
        // find less (a jet it corrects), the plan before them stands.
        if (planned_or_unblowable_pct(result) + 1e-9 < std::min(before_pct, options.coverage_target_pct)) {
          restore(before);
          t.kept = false;
        } else {
          result.redundant_viewpoints += dropped;
        }
        t.dropped.resize(static_cast<std::size_t>(dropped));
        result.tightening = std::move(t);
        add_timing(result, "fill_in", tighten_watch.seconds());
      }
    }
  }
  if (tour) {
    // Algorithm 1: exact geodesics between adjacent generators, then the TSP.
    report_progress(progress, "geodesics", 0.0);
    Stopwatch watch;
    ClusterGeodesicsOptions geodesic_options;
    geodesic_options.keep_patch_distances = false;  // coverage has its own discs
    geodesic_options.exact_radius_m = r_c;
    geodesic_options.kernel = options.geodesic_kernel;
    if (progress) geodesic_options.on_progress = [&](double f) { progress("geodesics", f); };
    result.geodesics = cluster_geodesics(result.input.mesh, *result.segmentation, geodesic_options);
    add_timing(result, "geodesics", watch.seconds());
    report_progress(progress, "geodesics", 1.0);
    report_progress(progress, "tour", 0.0);
    Stopwatch tour_watch;
    result.tour = coverage_tour(result.input.mesh, *result.segmentation, *result.geodesics, options.tour);
    add_timing(result, "tour", tour_watch.seconds());
    report_progress(progress, "tour", 1.0);
  }
  if (robot) {
    report_progress(progress, "robot", 0.0);
    Stopwatch watch;
    if (!caster) caster.emplace(result.input.mesh);
    result.robot = plan_robot(result.input.mesh, *result.view, *result.tour, options.cell, robot_options,
                              [&](double f) { report_progress(progress, "robot", f); }, &*caster);
    add_timing(result, "robot", watch.seconds());
    report_progress(progress, "robot", 1.0);
    // What the program really blows: the executed viewpoints, with the rays
    // the arm uses.
    Stopwatch delivered_watch;
    std::vector<Shot> shots;
    for (const std::int32_t c : result.robot->order) {
      const RobotViewpoint& r = result.robot->viewpoints[static_cast<std::size_t>(c)];
      shots.push_back({c, r.chosen_position, r.chosen_direction});
    }
    result.delivered_counts = delivered_counts(result.input.mesh, *caster, result.discs->faces,
                                               result.discs->distances, shots, delivery);
    result.delivered_coverage = coverage_metrics(result.input.mesh, result.delivered_counts,
                                                 static_cast<std::int64_t>(shots.size()));
    add_timing(result, "delivered_coverage", delivered_watch.seconds());
  }
  return result;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> plan_artifacts(const PlanResult& result,
                                                                const PlanOptions& options) {
  std::vector<std::pair<std::string, std::string>> files;
  auto add = [&files](const char* name, std::string bytes) { files.emplace_back(name, std::move(bytes)); };
  Json report;
  report["tool"] = "coverpath";
  report["version"] = kVersion;
  report["input"] = input_to_json(result.input);
  report["mesh"] = to_json(result.input.report);
  if (options.read.repair) report["mesh_after_repair"] = to_json(result.repaired_report);
  report["parameters"] = {
      {"units", to_string(options.read.units)},
      {"repair", options.read.repair},
      {"auto_mm_diagonal_threshold", options.read.auto_mm_diagonal_threshold},
  };
  if (result.segmentation) {
    const Segmentation& seg = *result.segmentation;
    const Json j = segmentation_to_json(seg, segment_options(options), file_faces(result.input, options),
                                        result.input.report.num_faces);
    add("segmentation.json", dump_json(j));
    add("clusters.ply", clusters_ply(result.input.mesh, seg));
    report["parameters"]["segment"] = j["parameters"];
    report["parameters"]["segment"]["metric"] = to_string(options.segment.metric);
    report["parameters"]["segment"]["num_clusters"] = options.segment.num_clusters;
    report["segment"] = {{"num_clusters", seg.clusters.size()},
                         {"iterations", seg.iterations},
                         {"converged", seg.converged},
                         {"merged_pieces", seg.merged_pieces},
                         {"metrics", j["metrics"]},
                         {"seconds", {{"init", seg.seconds_init}, {"lloyd", seg.seconds_lloyd}, {"connect", seg.seconds_connect}}},
                         {"warnings", seg.warnings}};
  }
  if (result.tour) {
    const Json j = tour_to_json(*result.tour, *result.geodesics, options.tour, file_faces(result.input, options));
    add("path.json", dump_json(j));
    add("path.ply", tour_ply(*result.tour));
    report["parameters"]["tour"] = j["parameters"];
    const ClusterGeodesics& g = *result.geodesics;
    report["tour"] = {{"length_m", result.tour->length_m},
                      {"on_surface_m", result.tour->on_surface_m},
                      {"in_air_m", result.tour->in_air_m},
                      {"hops", result.tour->hops},
                      {"lower_bound_m", result.tour->lower_bound_m},
                      {"gap_pct", result.tour->gap_pct},
                      {"adjacent_pairs", g.pairs.size()},
                      {"unreachable_pairs", g.unreachable_pairs + result.tour->unreachable_pairs},
                      {"duplicate_patch_faces", g.duplicate_faces},
                      {"largest_sweep_mb", static_cast<double>(g.largest_sweep_bytes) / 1e6},
                      {"mean_patch_faces", g.patch_faces.empty() ? 0.0 : double(g.patch_faces_total) / g.patch_faces.size()},
                      {"seconds", {{"geodesics", g.seconds}, {"dijkstra", result.tour->seconds_dijkstra}, {"tsp", result.tour->seconds_tsp}}},
                      {"warnings", result.tour->warnings}};
  }
  if (result.view) {
    const ViewResult& v = *result.view;
    const ViewOptions view = view_options(options);
    Json viewpoints = viewpoints_to_json(v, view);
    if (result.robot) add_robot_to_viewpoints(viewpoints, *result.robot, options.cell);
    add("viewpoints.json", dump_json(viewpoints));
    add("viewpoints.ply", viewpoints_ply(v));
    report["parameters"]["view"] = {{"standoff_m", view.standoff_m},
                                    {"min_standoff_m", std::min(options.nozzle.min_standoff_m, view.standoff_m)},
                                    {"nozzle_radius_m", view.nozzle_radius_m},
                                    {"cap_angle_rad", view.cap_angle_rad},
                                    {"candidate_rays", v.candidates.directions.size()}};
    std::vector<std::int32_t> unblowable;
    const auto to_file = file_faces(result.input, options);
    for (std::size_t f = 0; f < result.unblowable.size(); ++f) {
      if (result.unblowable[f]) unblowable.push_back(to_file.empty() ? static_cast<std::int32_t>(f) : to_file[f]);
    }
    report["parameters"]["coverage_target_pct"] = options.coverage_target_pct;
    Json fill = nullptr;
    if (result.fill_in) {
      const FillInResult& f = *result.fill_in;
      fill = {{"viewpoints", f.shots.size()},
              {"ccvt_clusters", result.ccvt_clusters},
              {"candidates", f.candidates},
              {"rounds", f.rounds},
              {"pruned", f.pruned},
              {"turned", result.turned_to_clear_jets},
              {"before_pct", f.before_pct},
              {"estimated_after_pct", f.after_pct},
              {"seconds", f.seconds}};
      if (result.aim_moves) {
        const AimMoves& a = *result.aim_moves;
        fill["moved_aims"] = {{"gaps", a.gaps},          {"moved", a.moved},         {"passes", a.passes},
                              {"before_pct", a.before_pct}, {"after_pct", a.after_pct}, {"seconds", a.seconds},
                              {"kept", a.kept}};
      }
      if (result.tightening) {
        const Tightening& t = *result.tightening;
        fill["tightened"] = {{"rounds", t.rounds},          {"tried", t.tried},         {"moved", t.moved},
                             {"left_out", t.dropped.size()}, {"before_pct", t.before_pct}, {"after_pct", t.after_pct},
                             {"work_faces", t.work},         {"seconds", t.seconds},    {"kept", t.kept}};
      }
    }
    report["view"] = {{"viewpoints", v.viewpoints.size()},
                      {"fill_in", fill},
                      {"unblowable_faces", unblowable},
                      {"clear", v.clear},
                      {"corrected", v.corrected},
                      {"occluded", v.occluded},
                      {"jet_visibility_mean", v.jet_visibility_mean},
                      {"jet_visibility_min", v.jet_visibility_min},
                      {"rays_cast", v.rays_cast},
                      {"seconds", {{"candidates", v.seconds_candidates},
                                   {"bvh", v.seconds_bvh},
                                   {"occlusion", v.seconds_occlusion},
                                   {"jet_visibility", v.seconds_visibility}}}};
  }
  if (result.robot) {
    const RobotPlan& r = *result.robot;
    add("trajectory.json", dump_json(trajectory_to_json(r, options.cell)));
    add("trajectory.csv", trajectory_csv(r, options.cell));
    add("toolpath.yaml", toolpath_yaml(r, options.cell));
    report["parameters"]["robot"] = {{"cell", options.cell.source.empty() ? std::string("default") : options.cell.source.string()},
                                     {"robot", options.cell.robot.name},
                                     {"theta_r_rad", options.robot.theta_r_rad},
                                     {"rotation_steps", options.robot.rotation_steps},
                                     {"dwell_s", options.cell.dwell_s},
                                     {"speed_scale", options.cell.speed_scale},
                                     {"collision_margin_m", options.cell.collision_margin_m},
                                     {"check_step_rad", options.robot.check_step_rad}};
    report["robot"] = robot_report(r, options.cell);
  }
  report["metrics"] = summary_metrics(result, options);
  Json timings = Json::object();
  double total = 0.0;
  for (const auto& t : result.timings) {
    timings[t.stage] = t.seconds;
    total += t.seconds;
  }
  timings["total"] = total;
  report["timings_s"] = timings;
  Json resources = Json::object();
  double peak = 0.0;
  for (const auto& t : result.timings) {
    resources[t.stage] = {{"cpu_seconds", t.cpu_seconds}, {"peak_rss_mb", t.peak_rss_mb}};
    peak = std::max(peak, t.peak_rss_mb);
  }
  resources["peak_rss_mb"] = peak;
  report["resources"] = resources;
  if (result.work) {
    const WorkEstimate& w = *result.work;
    report["preflight"] = {{"viewpoints_estimate", w.viewpoints}, {"candidate_rays", w.candidate_rays},
                           {"rotations", w.rotations}, {"setup_candidates", w.setup_candidates},
                           {"ray_poses", w.ray_poses}, {"max_work", options.max_work}};
  }
  // report.json last: when it is there, every other artifact is too.
  add("report.html", plan_report_html(result, options, report));
  add("report.json", dump_json(report));
  return files;
}

void write_plan_artifacts(const PlanResult& result, const PlanOptions& options,
                          const std::filesystem::path& out_dir) {
  for (const auto& [name, bytes] : plan_artifacts(result, options)) write_file_atomic(out_dir / name, bytes);
}

}  // namespace coverpath
