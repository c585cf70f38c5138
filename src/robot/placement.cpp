#include "detail/placement.h"

#include "coverpath/robot/serial_chain.h"

#include <nlopt.hpp>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>

namespace coverpath::detail {
namespace {

// What one position scores: the viewpoints reached, then (below one
// viewpoint's worth) the mean swing from home. Lower is better.
struct Score {
  bool valid = false;
  std::int32_t reached = 0;
  double value = std::numeric_limits<double>::infinity();
};

}  // namespace

Placement placement(const TriMesh& part, const Cell& cell) {
  Placement p{with_holder(cell), Eigen::Isometry3d::Identity()};
  p.part_pose = p.cell.part_pose(part);
  return p;
}

PlacementResult search_placement(const TriMesh& part, const std::shared_ptr<const PartModel>& model, const Cell& cell,
                                 const RobotOptions& options, const ViewResult& view,
                                 const std::vector<ViewpointRays>& rays, const std::vector<std::uint8_t>& asked) {
  const auto start = std::chrono::steady_clock::now();
  const PlacementSearch& search = cell.placement;
  PlacementResult out;
  out.searched = true;
  out.start_m = cell.part_position_m;
  const double height = cell.part_position_m.z();
  // The upper arm and forearm: a UR's a2 and a3; a URDF arm's reach without its flange.
  const double arm = cell.robot.chain != nullptr ? arm_reach(cell.robot) - cell.robot.chain->tip.translation().norm()
                                                 : std::abs(cell.robot.a2) + std::abs(cell.robot.a3);
  const double inner = search.radius_m.x() > 0.0 ? search.radius_m.x() : 0.5 * arm;
  const double outer = search.radius_m.y() > 0.0 ? search.radius_m.y() : 0.9 * arm;
  const double from = search.azimuth_rad.x(), to = search.azimuth_rad.y();
  std::int32_t best_reached = 0;
  Score best;
  Eigen::Vector3d best_position = cell.part_position_m;

  auto evaluate = [&](const Eigen::Vector3d& position) {
    ++out.evaluations;
    Cell here = cell;
    here.part_position_m = position;
    const Placement placed = placement(part, here);
    const CollisionChecker checker(placed.cell, model, placed.part_pose, options);
    const PoseReach r = reach_in_pose(checker, placed.cell, options, placed.part_pose, view, rays, asked, best_reached);
    Score s;
    if (!r.rejected.empty() || r.gave_up || r.reached == 0) return s;
    s.valid = true;
    s.reached = r.reached;
    s.value = -static_cast<double>(r.reached) + std::min(0.999, r.swing_s / r.reached / 20.0);
    if (s.value < best.value) {
      best = s;
      best_reached = s.reached;
      best_position = position;
    }
    return s;
  };
  auto at = [&](double radius, double azimuth) {
    return Eigen::Vector3d(radius * std::cos(azimuth), radius * std::sin(azimuth), height);
  };

  // The cell's own position, then the grid.
  const Score own = evaluate(cell.part_position_m);
  out.start_reached = own.reached;
  const double dr = (outer - inner) / search.radii, da = (to - from) / search.azimuths;
  for (int i = 0; i < search.radii; ++i)
    for (int j = 0; j < search.azimuths; ++j) evaluate(at(inner + (i + 0.5) * dr, from + (j + 0.5) * da));

  // Nelder–Mead from the grid's best, in (radius, azimuth).
  if (search.refine_evaluations > 0 && best.valid) {
    const Eigen::Vector2d p(best_position.head<2>().norm(), std::atan2(best_position.y(), best_position.x()));
    if (p.x() >= inner && p.x() <= outer && p.y() >= from && p.y() <= to) {
      nlopt::opt opt(nlopt::LN_NELDERMEAD, 2);
      opt.set_lower_bounds({inner, from});
      opt.set_upper_bounds({outer, to});
      opt.set_initial_step({0.5 * dr, 0.5 * da});
      opt.set_maxeval(search.refine_evaluations);
      std::function<double(double, double)> objective = [&](double r, double a) {
        const Score s = evaluate(at(r, a));
        return s.valid ? s.value : 1.0;
      };
      opt.set_min_objective(
          [](unsigned, const double* x, double*, void* data) {
            return (*static_cast<std::function<double(double, double)>*>(data))(x[0], x[1]);
          },
          &objective);
      std::vector<double> x = {p.x(), p.y()};
      double value = 0.0;
      try {
        opt.optimize(x, value);
      } catch (const std::exception&) {
        // NLopt gives up on a flat objective (roundoff); the best seen stands.
      }
    }
  }
  out.position_m = best.valid ? best_position : cell.part_position_m;
  out.reached = best.valid ? best.reached : own.reached;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace coverpath::detail
