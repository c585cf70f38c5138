#include "detail/motion.h"

#include "coverpath/robot/time_optimal.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace coverpath::detail {
namespace {

// The timing grid's spacing on straight pieces (blends take a hundredth of
// their radius): exact there but at the profile's switches.
constexpr double kGridRad = 5e-3;

// A stretch of motion from rest to rest: its waypoints and, per waypoint,
// the viewpoint it passes without stopping (-1: none).
struct Run {
  std::vector<Joints> waypoints;
  std::vector<std::int32_t> passes;
  std::size_t first_leg = 0, legs = 0;
};

// The run's blended path with every blend that collides made sharp (and
// the blends beside it redone), or null when no corner could be blended.
std::shared_ptr<const TimedPath> blend(const CollisionChecker& checker, const Run& run, double deviation_rad,
                                       double step_rad, const Joints& speed, const Joints& accel,
                                       std::int32_t& kept_sharp) {
  const std::size_t n = run.waypoints.size();
  if (n < 3) return nullptr;
  std::vector<double> deviation(n, deviation_rad);
  deviation[0] = deviation[n - 1] = 0.0;
  std::vector<char> through(n, 0);
  for (std::size_t i = 0; i < n; ++i) through[i] = run.passes[i] >= 0;
  // Each round makes at least one more corner sharp, and with every corner
  // sharp the path is the planned legs again: at most n rounds.
  for (std::size_t round = 0; round <= n; ++round) {
    BlendedPath path(run.waypoints, deviation, through);
    if (path.blends() == 0) return nullptr;
    const std::vector<BlendedPath::Span> spans = path.spans();
    std::vector<char> hit(spans.size(), 0);
    tbb::parallel_for(std::size_t{0}, spans.size(), [&](std::size_t k) {
      const BlendedPath::Span& span = spans[k];
      if (!span.arc) {
        // A straight piece as the planner checks one (a sharp-ended piece is
        // a planned leg's segment, and gets the same verdict).
        hit[k] = !checker.motion_free(path.position(span.start), path.position(span.end));
        return;
      }
      // Arc length bounds every joint's change: samples at most step_rad apart on each.
      const int pieces = std::max(1, static_cast<int>(std::ceil((span.end - span.start) / step_rad)));
      for (int i = 0; i <= pieces && !hit[k]; ++i) {
        hit[k] = checker.in_collision(path.position(span.start + (span.end - span.start) * i / pieces));
      }
    });
    bool any = false, changed = false;
    for (std::size_t k = 0; k < spans.size(); ++k) {
      if (!hit[k]) continue;
      any = true;
      for (std::size_t i = spans[k].first; i <= spans[k].last; ++i) {
        if (i > 0 && i + 1 < n && deviation[i] > 0.0) {
          deviation[i] = 0.0;
          ++kept_sharp;
          changed = true;
        }
      }
    }
    if (any && !changed) return nullptr;  // what collides is no blend's: stop at every waypoint as planned
    if (!any) return std::make_shared<const TimedPath>(std::move(path), speed, accel, kGridRad);
  }
  return nullptr;
}

}  // namespace

TimedProgram time_blended(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                          const std::vector<std::vector<Joints>>& legs, const std::vector<std::int32_t>& viewpoints) {
  const Joints speed = cell.robot.max_velocity * cell.speed_scale, accel = cell.robot.max_acceleration * cell.speed_scale;
  TimedProgram out;
  if (options.blend_rad <= 0.0) {
    out.moves = time_program(legs, viewpoints, speed, accel, cell.dwell_s);
    out.rest_to_rest_s = out.moves.empty() ? 0.0 : out.moves.back().start_s + out.moves.back().duration_s;
    return out;
  }
  // The runs: each leg on its own when the nozzle dwells at its viewpoint,
  // else every leg in one, passing the viewpoints.
  std::vector<Run> runs;
  for (std::size_t leg = 0; leg < legs.size(); ++leg) {
    if (runs.empty() || cell.dwell_s > 0.0) {
      runs.emplace_back();
      runs.back().first_leg = leg;
    }
    Run& run = runs.back();
    for (std::size_t w = run.waypoints.empty() ? 0 : 1; w < legs[leg].size(); ++w) {
      run.waypoints.push_back(legs[leg][w]);
      run.passes.push_back(-1);
    }
    ++run.legs;
    if (cell.dwell_s <= 0.0 && leg < viewpoints.size()) run.passes.back() = viewpoints[leg];
  }
  double t = 0.0;
  auto shifted = [&](TimedMove m) {
    m.start_s = t;
    t += m.duration_s;
    out.moves.push_back(std::move(m));
  };
  for (const Run& run : runs) {
    // The run rest to rest, as time_program times the whole program: its
    // legs, each followed by its viewpoint's dwell.
    const auto first = legs.begin() + static_cast<std::ptrdiff_t>(run.first_leg);
    const std::vector<std::vector<Joints>> run_legs(first, first + static_cast<std::ptrdiff_t>(run.legs));
    const std::size_t dwell_from = std::min(run.first_leg, viewpoints.size());
    const std::size_t dwell_to = std::min(run.first_leg + run.legs, viewpoints.size());
    const std::vector<std::int32_t> run_viewpoints(viewpoints.begin() + static_cast<std::ptrdiff_t>(dwell_from),
                                                   viewpoints.begin() + static_cast<std::ptrdiff_t>(dwell_to));
    std::vector<TimedMove> rest = time_program(run_legs, run_viewpoints, speed, accel, cell.dwell_s);
    const double rest_s = rest.empty() ? 0.0 : rest.back().start_s + rest.back().duration_s;
    out.rest_to_rest_s += rest_s;
    // Its last dwell follows the run either way.
    const bool ends_dwelling = !rest.empty() && rest.back().viewpoint >= 0 && rest.back().duration_s > 0.0;
    std::shared_ptr<const TimedPath> timed;
    if (run.waypoints.size() > 2) {
      std::int32_t sharp = 0;
      timed = blend(checker, run, options.blend_rad, options.check_step_rad, speed, accel, sharp);
      out.kept_sharp += sharp;
      if (timed && timed->duration() >= rest_s - (ends_dwelling ? rest.back().duration_s : 0.0)) timed.reset();
    }
    if (!timed) {
      for (TimedMove& m : rest) shifted(std::move(m));
      continue;
    }
    out.blended += static_cast<std::int32_t>(timed->path().blends());
    // The path's stretches between the viewpoints it passes, each followed by
    // its (zero) dwell; then the run's own dwell.
    double from = 0.0;
    auto stretch = [&](double until) {
      if (until <= from) return;
      TimedMove m;
      m.path = timed;
      m.path_start_s = from;
      m.duration_s = until - from;
      m.from = timed->sample(from).position;
      m.to = timed->sample(until).position;
      shifted(std::move(m));
      from = until;
    };
    for (std::size_t i = 0; i < run.waypoints.size(); ++i) {
      if (run.passes[i] < 0) continue;
      stretch(timed->time_at(timed->path().waypoint_s(i)));
      TimedMove dwell;
      dwell.from = dwell.to = run.waypoints[i];
      dwell.viewpoint = run.passes[i];
      shifted(std::move(dwell));
    }
    stretch(timed->duration());
    if (ends_dwelling) shifted(rest.back());
  }
  return out;
}

}  // namespace coverpath::detail
