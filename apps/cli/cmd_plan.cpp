// coverpath plan: the whole pipeline, from a mesh file to a folder of artifacts.
#ifdef COVERPATH_HAVE_CGAL_GEODESIC
#include "coverpath/geodesic/cgal_geodesic.h"
#endif
#include "cli.h"
#include "mesh_options.h"
#include "segment_options.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/pipeline.h"
#include "coverpath/report/thumbnail.h"
#include "coverpath/robot/robot_io.h"

#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <array>
#include <memory>
#include <set>
#include <thread>
#include <vector>

namespace coverpath::cli {

namespace {

// For the batch's tests: COVERPATH_TEST_HOOK="crash=NAME,hang=NAME,oom=NAME"
// makes the plan of the mesh file named NAME crash (SIGSEGV), hang, or
// allocate until it runs out of memory, as a real failure would.
void run_test_hook(const std::string& mesh_path) {
  const char* hook = std::getenv("COVERPATH_TEST_HOOK");
  if (hook == nullptr) return;
  const std::string name = std::filesystem::path(mesh_path).filename().string();
  std::string spec(hook);
  for (std::size_t at = 0; at <= spec.size();) {
    const std::size_t end = std::min(spec.find(',', at), spec.size());
    const std::string item = spec.substr(at, end - at);
    at = end + 1;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || item.substr(eq + 1) != name) continue;
    const std::string what = item.substr(0, eq);
    if (what == "crash") std::raise(SIGSEGV);
    if (what == "hang") {
      for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
    }
    if (what == "oom") {
      std::vector<std::unique_ptr<char[]>> blocks;
      for (;;) {
        blocks.emplace_back(new char[256u << 20]);
        std::memset(blocks.back().get(), 1, 256u << 20);
      }
    }
  }
}

Runner add_pipeline_command(CLI::App& app, const GlobalFlags& flags, const char* name, const char* help,
                            std::set<Stage> stages) {
  const bool robot = stages.contains(Stage::kRobot);
  const bool tour = stages.contains(Stage::kTour), view = stages.contains(Stage::kView);
  auto* command = app.add_subcommand(name, help);
  struct Args {
    MeshInput input;
    SegmentInput segment;
    TourOptions tour;
    ViewOptions view;
    double min_standoff_m = Nozzle::kDefaultMinStandoff;
    std::string segmentation_file;
    std::string cell_file;
    std::string start;
    std::string geodesic = "own";
    bool open = false;
    bool beyond_reach = false;
    double max_work = 2e7;
    double coverage_target_pct = 99.5;
    std::int32_t tighten_rounds = FillInOptions{}.tighten_rounds;
    std::string coverage_method = "shape";
    bool paper = false;
    std::string out;
    bool force = false;
    bool thumbnail = false;
  };
  auto args = std::make_shared<Args>();
  args->input.add_to(*command);
  command->add_option("-o,--out", args->out, "Output folder (created if missing)")->required();
  command->add_flag("--force", args->force, "Write into a non-empty output folder");
  command->add_flag("--thumbnail", args->thumbnail,
                    "Also write thumbnail.png, a small picture of the part (orange: what the plan does not clean)");
  args->segment.add_to(*command);
  if (tour || view) {
    command->add_option("--segmentation", args->segmentation_file,
                        "Use this segmentation.json (of the same mesh) instead of segmenting")
        ->check(CLI::ExistingFile);
  }
  if (view) {
    command->add_option("--standoff", args->view.standoff_m, "Nozzle standoff r_s in metres (default 0.05)")
        ->check(CLI::PositiveNumber);
    command
        ->add_option("--min-standoff", args->min_standoff_m,
                     "Shortest standoff in metres a fill-in shot may come to where every jet at the standoff is "
                     "blocked (bores, deep pockets; its footprint shrinks in proportion) (default 0.02; equal to "
                     "--standoff: never closer)")
        ->check(CLI::PositiveNumber);
    command->add_option("--cap-angle", args->view.cap_angle_rad,
                        "Candidate rays: cap angle phi in rad, in (0, pi/2) (default pi/3)");
    command->add_flag("!--no-jet-visibility", args->view.jet_visibility, "Skip the per-viewpoint jet visibility");
    auto* target = command
                       ->add_option("--coverage-target", args->coverage_target_pct,
                                    "Planned coverage plus unblowable area to reach, in % (default 99.5; 0: none): "
                                    "fill-in viewpoints are added until it is met")
                       ->check(CLI::Range(0.0, 100.0));
    auto* method = command
                       ->add_option("--coverage-method", args->coverage_method,
                                    "How: shape (1.3x round clusters that keep off sharp edges, then fill-in "
                                    "viewpoints; default) or fill-in (the paper's clusters, then fill-in viewpoints)")
                       ->check(CLI::IsMember({"fill-in", "shape"}));
    auto* tighten = command
                        ->add_option("--tighten-rounds", args->tighten_rounds,
                                     "After the fill-in, rounds that leave the weakest shots out on trial while the "
                                     "others move into what they blew: fewer viewpoints for the same target, in more "
                                     "time (default 8; 0: none)")
                        ->check(CLI::Range(0, 1000));
    command
        ->add_flag("--paper", args->paper,
                   "The paper's method exactly: m = A/(pi r_c^2) clusters and no fill-in (Table I)")
        ->excludes(target)
        ->excludes(method)
        ->excludes(tighten);
  }
  if (robot) {
    command->add_option("--cell", args->cell_file, "Robot cell YAML (docs/robot.md; default: the paper's UR3e cell)");
    command->add_flag("--beyond-reach", args->beyond_reach,
                      "Plan a part larger across than the arm reaches (refused otherwise): what the arm reaches");
    command->add_option("--max-work", args->max_work,
                        "Refuse a job whose robot stage may weigh more ray poses than this (viewpoints x candidate rays "
                        "x rotations x setup candidates; report.json preflight)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
  }
  if (tour) {
    command->add_flag("--open", args->open, "Plan an open path instead of a closed tour");
    command->add_option("--start", args->start,
                        "Open path: where it starts, a cluster id or a point x,y,z in metres (nearest generator)");
    command->add_option("--tour-time-s", args->tour.time_budget_s, "Wall-time safety net of the tour search per part in seconds (default 10); the search's fixed work decides unless this cuts it")
        ->check(CLI::PositiveNumber);
    command
        ->add_option("--geodesic", args->geodesic,
                     "The exact geodesic kernel of the tour: own (default) or cgal (CGAL's, to compare; only in a "
                     "build configured with -DCOVERPATH_GPL_GEODESIC=ON, which makes the binary GPL-3)")
        ->check(CLI::IsMember({"own", "cgal"}));
  }
  auto run_command = [args, &flags, stages, name, robot, view, command](bool& writing) -> int {
    PlanOptions options;
    options.read = args->input.read_options();
    options.segment = args->segment.resolved();
    options.stages = stages;
    options.tour = args->tour;
    options.view = args->view;
    options.nozzle.radius_m = options.segment.nozzle_radius_m;  // --nozzle-radius
    options.nozzle.standoff_m = options.view.standoff_m;        // --standoff
    options.nozzle.min_standoff_m = args->min_standoff_m;       // --min-standoff
    if (!view) {
      options.coverage_target_pct = 0.0;  // segment and tour: the paper's clusters, nothing to fill in
    } else if (args->paper) {
      use_paper_method(options);
    } else {
      options.coverage_target_pct = args->coverage_target_pct;
      options.fill_in.tighten_rounds = args->tighten_rounds;
      use_coverage_method(options, parse_coverage_method(args->coverage_method));
    }
    if (command->count("--metric") > 0) options.segment.metric = parse_metric(args->segment.metric);
    if (robot && !args->cell_file.empty()) {
      CellFile file = read_cell_file(args->cell_file);
      options.cell = std::move(file.cell);
      options.robot = file.robot;
    }
    options.segmentation_file = args->segmentation_file;
    options.beyond_reach = args->beyond_reach;
    options.max_work = args->max_work;
    options.tour.closed = !args->open;
    if (args->geodesic == "cgal") {
#ifdef COVERPATH_HAVE_CGAL_GEODESIC
      options.geodesic_kernel = cgal_geodesic_kernel();
#else
      throw OptionError("--geodesic cgal: this coverpath was built without CGAL's geodesics (they are GPL-3); "
                        "configure with -DCOVERPATH_GPL_GEODESIC=ON to compare, or leave the own kernel");
#endif
    }
    if (!args->start.empty()) {
      if (!args->open) throw OptionError("--start needs --open: a closed tour has no start");
      options.tour.start = parse_tour_start(args->start);
    }
    run_test_hook(args->input.path);
    // Refuse a bad output folder before any work is done.
    prepare_output_dir(args->out, args->force);
    begin_output(args->out, name);
    Progress progress(flags);
    const PlanResult result = run_plan(args->input.path, options, [&](std::string_view stage, double f) {
      note_stage(stage);
      progress.update(stage, f);
    });
    if (result.segmentation) {
      for (const auto& w : result.segmentation->warnings) spdlog::warn("segment: {}", w);
    }
    if (result.tour) {
      for (const auto& w : result.tour->warnings) spdlog::warn("tour: {}", w);
    }
    const double done_pct = planned_or_unblowable_pct(result);  // what the coverage target is measured on
    if (result.fill_in && done_pct < options.coverage_target_pct) {
      spdlog::warn("fill-in: planned coverage plus unblowable area reaches {:.2f} %, short of --coverage-target {:.1f} "
                   "%: no candidate shot blows what is left (see report.html's layers)",
                   done_pct, options.coverage_target_pct);
    }
    if (result.robot) {
      for (const auto& w : result.robot->warnings) spdlog::warn("robot: {}", w);
    }
    spdlog::info("{}: {} faces, units {} ({})", result.input.path.string(), result.input.mesh.num_faces(),
                 to_string(result.input.units), result.input.units_reason);
    writing = true;
    write_plan_artifacts(result, options, args->out);
    if (args->thumbnail) {
      // Orange: what the program does not deliver, or (without the robot) what the plan does not blow.
      const std::vector<std::int32_t>& counts =
          result.delivered_coverage ? result.delivered_counts : result.planned_counts;
      std::vector<std::uint8_t> marked;
      if (counts.size() == static_cast<std::size_t>(result.input.mesh.num_faces())) {
        marked.reserve(counts.size());
        for (const std::int32_t c : counts) marked.push_back(c == 0 ? 1 : 0);
      }
      ThumbnailOptions picture;
      if (result.robot && !result.robot->setups.empty()) picture.rotation = result.robot->setups.front().part_pose.linear();
      write_file_atomic(std::filesystem::path(args->out) / "thumbnail.png",
                        render_thumbnail_png(result.input.mesh, marked, picture));
    }
    end_output(true, "");
    if (!flags.quiet) {
      std::printf("coverpath %s: %s (%d faces, %s)\n", name, result.input.path.c_str(), result.input.mesh.num_faces(),
                  result.input.units_reason.c_str());
      if (result.segmentation) {
        const Segmentation& s = *result.segmentation;
        std::printf("  segment: %d clusters, %d iterations%s, RSD %.2f %%, F_unreach %.2f %%\n", result.ccvt_clusters,
                    s.iterations, s.converged ? "" : " (not converged)", s.metrics.rsd_pct, s.metrics.f_unreach_pct);
      }
      if (result.tour) {
        const CoverageTour& t = *result.tour;
        std::printf("  tour: %s over %zu generators, %.4f m, %.2f %% above the Held-Karp bound; geodesics %.2f s\n",
                    t.closed ? "closed" : "open", t.order.size(), t.length_m, t.gap_pct, result.geodesics->seconds);
      }
      if (result.aim_moves && result.aim_moves->gaps > 0) {
        const AimMoves& a = *result.aim_moves;
        std::printf("  gaps: %d left by the clusters' shots; %d aims moved into them, %.2f -> %.2f %%, %.2f s%s\n",
                    a.gaps, a.moved, a.before_pct, a.after_pct, a.seconds,
                    a.kept ? "" : " (not kept: the fill-in needs fewer shots without)");
      }
      if (result.fill_in) {
        const FillInResult& f = *result.fill_in;
        std::printf("  fill-in: %zu more viewpoints for the %.2f %% left (target %.1f %%%s), %lld candidates, %.2f s\n",
                    f.shots.size(), 100.0 - f.before_pct, options.coverage_target_pct,
                    done_pct >= options.coverage_target_pct ? ", met" : ", not met",
                    static_cast<long long>(f.candidates), f.seconds);
        // Those tightening left out are said on its own line.
        const std::int32_t redundant =
            result.redundant_viewpoints -
            (result.tightening && result.tightening->kept ? static_cast<std::int32_t>(result.tightening->dropped.size()) : 0);
        if (redundant > 0) {
          std::printf("  redundant: %d viewpoint%s left out, the others blow what %s blew (target kept)\n", redundant,
                      redundant == 1 ? "" : "s", redundant == 1 ? "it" : "they");
        }
        if (result.tightening && result.tightening->rounds > 0) {
          const Tightening& t = *result.tightening;
          std::printf("  tightened: %zu viewpoints left out, %d moves, %d rounds (%d shots tried), %.2f s%s\n",
                      t.dropped.size(), t.moved, t.rounds, t.tried, t.seconds,
                      t.kept ? "" : " (not kept: the view stage found the target missed)");
        }
      }
      if (result.view) {
        const ViewResult& v = *result.view;
        std::printf("  viewpoints: %zu (%lld clear, %lld corrected, %lld occluded), jet visibility %.1f %% (worst %.1f %%)\n",
                    v.viewpoints.size(), static_cast<long long>(v.clear), static_cast<long long>(v.corrected),
                    static_cast<long long>(v.occluded), 100.0 * v.jet_visibility_mean, 100.0 * v.jet_visibility_min);
      }
      if (result.robot) {
        const RobotPlan& r = *result.robot;
        std::printf("  robot: %s, %lld reachable, %lld corrected, %lld unrecoverable; execution %.1f s (%.2f s per "
                    "viewpoint executed), planning %.2f s (%lld collision checks)\n",
                    options.cell.robot.name.c_str(), static_cast<long long>(r.reachable),
                    static_cast<long long>(r.corrected), static_cast<long long>(r.unrecoverable), r.execution_s,
                    r.order.empty() ? 0.0 : r.execution_s / static_cast<double>(r.order.size()), r.seconds,
                    static_cast<long long>(r.collision_checks));
        if (r.ordered_by_joint_time && r.lower_bound_s > 0.0) {
          std::printf("  sequence: by joint time, moves %.1f s (in the tour's order %.1f s; no order of these "
                      "configurations moves in less than %.1f s)\n",
                      r.dp_cost_s, r.tour_order_cost_s, r.lower_bound_s);
        }
        if (r.blend_rad > 0.0) {
          std::printf("  motion: time-optimal, %d corners passed without stopping", r.blended_corners);
          if (r.sharp_corners > 0) std::printf(" (%d kept sharp: their blend collides)", r.sharp_corners);
          std::printf("; %.1f s stopping at every waypoint\n", r.rest_to_rest_s);
        }
        if (uses_setups(options.cell)) {
          std::printf("  setups: %zu", r.setups.size());
          if (r.choice) {
            std::printf(" of %zu weighed (%.2f s), reaching %d of the %d viewpoints any of them reaches",
                        r.choice->candidates.size(), r.choice->seconds, r.choice->reached, r.choice->reachable_by_any);
          }
          std::printf("\n");
          for (const SetupPlan& s : r.setups) {
            std::printf("    %s %zu viewpoints, %.1f s.\n", s.instruction.c_str(), s.order.size(), s.execution_s);
          }
        }
      }
      if (result.coverage) {
        std::printf("  coverage: %.1f %% within r_c of a generator (overlap %.1f %%)", result.coverage->coverage_pct,
                    result.coverage->overlap_pct);
        if (result.planned_coverage) {
          std::printf("; planned %.1f %%", result.planned_coverage->coverage_pct);
          if (!result.unblowable.empty()) std::printf(", with the unblowable %.1f %%", done_pct);
        }
        if (result.delivered_coverage) {
          std::printf("; delivered by the program %.1f %% (overlap %.1f %%)", result.delivered_coverage->coverage_pct,
                      result.delivered_coverage->overlap_pct);
        }
        std::printf("\n");
      }
      std::filesystem::path out_dir(args->out);
      if (out_dir.filename().empty()) out_dir = out_dir.parent_path();  // "out/" prints as "out/", not "out//"
      std::printf("outputs in %s/\n  report.json\n", out_dir.c_str());
      if (result.segmentation) std::printf("  segmentation.json\n  clusters.ply\n");
      if (result.tour) std::printf("  path.json\n  path.ply\n");
      if (result.view) std::printf("  viewpoints.json\n  viewpoints.ply\n");
      if (result.robot) std::printf("  trajectory.json\n  trajectory.csv\n  toolpath.yaml\n");
      if (args->thumbnail) std::printf("  thumbnail.png\n");
      std::printf("  report.html\nreport: %s (open it in a browser; it needs nothing else)\n",
                  std::filesystem::absolute(out_dir / "report.html").lexically_normal().c_str());
    }
    return 0;
  };
  // A failure after the output folder was prepared leaves the marker only
  // where some artifact was already written.
  return [run_command]() {
    bool writing = false;
    try {
      return run_command(writing);
    } catch (const std::exception& e) {
      end_output(writing, e.what());
      throw;
    }
  };
}

}  // namespace

Runner add_plan_command(CLI::App& app, const GlobalFlags& flags) {
  return add_pipeline_command(app, flags, "plan", "Run every stage on a part and write the artifacts to OUT",
                              {Stage::kMesh, Stage::kSegment, Stage::kTour, Stage::kView, Stage::kRobot});
}

Runner add_robot_command(CLI::App& app, const GlobalFlags& flags) {
  return add_pipeline_command(app, flags, "robot",
                              "Plan the robot program for a part: segment, tour, viewpoints, IK, collision-free "
                              "trajectory; write to OUT",
                              {Stage::kMesh, Stage::kSegment, Stage::kTour, Stage::kView, Stage::kRobot});
}

Runner add_view_command(CLI::App& app, const GlobalFlags& flags) {
  return add_pipeline_command(app, flags, "view",
                              "Segment a part and give every cluster a nozzle viewpoint with a clear ray; write to OUT",
                              {Stage::kMesh, Stage::kSegment, Stage::kView});
}

Runner add_tour_command(CLI::App& app, const GlobalFlags& flags) {
  return add_pipeline_command(app, flags, "tour",
                              "Segment a part and plan its geodesic coverage tour (Algorithm 1); write to OUT",
                              {Stage::kMesh, Stage::kSegment, Stage::kTour});
}

Runner add_segment_command(CLI::App& app, const GlobalFlags& flags) {
  return add_pipeline_command(app, flags, "segment", "Read a part and segment it into clusters (CCVT); write to OUT",
                              {Stage::kMesh, Stage::kSegment});
}

}  // namespace coverpath::cli
