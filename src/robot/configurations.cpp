#include "detail/configurations.h"
#include "detail/sequence.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>

namespace coverpath::detail {

ViewpointRays usable_rays(const TriMesh& part, const RayCaster& caster, const CandidateRays& candidates,
                          const Viewpoint& v, double theta_r_rad) {
  ViewpointRays out;
  out.standoff_m = (v.position - v.surface_point).norm();
  const Eigen::Vector3d face_normal = v.face >= 0 ? part.normal(v.face) : v.normal;
  visit_clear_rays(caster, candidates, v.surface_point, face_normal, v.normal, out.standoff_m, 1e-6 * part.diagonal(),
                   theta_r_rad, [&](const ViewRay& r) {
                     out.rays.push_back(r);
                     return false;
                   });
  return out;
}

Reach reach(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
            const Eigen::Isometry3d& part_pose, const Viewpoint& v, const ViewpointRays& rays, Search search,
            std::span<const Joints> seeds) {
  Reach out;
  std::vector<Joints> starts(seeds.begin(), seeds.end());
  starts.push_back(cell.home);
  bool any_ik = false, any_tool_hit = false;
  for (std::size_t k = 0; k < rays.rays.size() && out.nodes.empty(); ++k) {
    const Eigen::Vector3d& ray = rays.rays[k].ray;
    const Eigen::Vector3d tip = v.surface_point + rays.standoff_m * ray;
    const Eigen::Matrix3d base_frame = frame_with_z(-ray);
    // The flange, in the robot base frame, for the TCP at the tip rotated by θ about the jet.
    auto flange_at = [&](double theta) {
      Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
      tcp.linear() = base_frame * Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      tcp.translation() = tip;
      return flange_for_tcp(cell, part_pose * tcp);
    };
    // The nozzle's own position decides for every θ and branch at once.
    if (checker.tool_in_collision(flange_at(0.0))) {
      any_tool_hit = true;
      continue;
    }
    const bool first = search != Search::kAll;
    if (options.free_roll) {
      // The nozzle and the wrist are round about the jet, so a turn θ about
      // it turns the last joint alone: every θ has the same other joints and
      // the same collisions. One rotation's branches, with the last joint
      // held where it is at home; θ follows from the held angle.
      // A numeric arm's first search asks for one solution, then for every
      // branch when that one collides (the closed form gives all at once).
      for (const int wanted : {first && cell.robot.numeric() ? 1 : 8, 8}) {
        // Numeric IK starts from the neighbours' configurations, then from
        // home: deterministic, and near.
        for (Joints q : inverse_kinematics(cell.robot, flange_at(0.0), 0.0, starts, wanted)) {
          any_ik = true;
          const int roll = cell.robot.roll_joint();
          const double theta = std::remainder(cell.home[roll] - q[roll], 2.0 * M_PI);
          q[roll] = cell.home[roll];
          if (checker.in_collision(q)) continue;
          out.nodes.push_back({q, theta < 0.0 ? theta + 2.0 * M_PI : theta});
          if (first) break;
        }
        if (!out.nodes.empty() || wanted == 8 || !any_ik) break;
      }
    } else {
      const int stride = search == Search::kCoarse ? 3 : 1;
      for (int step = 0; step < options.rotation_steps; step += stride) {
        const double theta = 2.0 * M_PI * step / options.rotation_steps;
        for (const Joints& q : inverse_kinematics(cell.robot, flange_at(theta))) {
          any_ik = true;
          if (checker.in_collision(q)) continue;
          out.nodes.push_back({q, theta});
          if (first) break;
        }
        if (first && !out.nodes.empty()) break;
      }
    }
    if (!out.nodes.empty()) out.ray = static_cast<std::int32_t>(k);
  }
  if (out.nodes.empty()) {
    out.reason = rays.rays.empty()           ? "every candidate ray within theta_r is occluded by the part"
                 : !any_ik && any_tool_hit ? "the nozzle collides on every clear ray that it does not leave out of reach"
                 : !any_ik                 ? "no clear ray has an inverse-kinematics solution (out of reach)"
                                           : "every inverse-kinematics solution of every clear ray collides";
  }
  return out;
}

PoseReach reach_in_pose(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                        const Eigen::Isometry3d& part_pose, const ViewResult& view,
                        const std::vector<ViewpointRays>& rays, const std::vector<std::uint8_t>& asked,
                        std::int32_t at_least, Search search) {
  const std::size_t m = view.viewpoints.size();
  PoseReach out;
  out.angle.assign(m, -1.0);
  out.reasons.assign(m, std::string());
  if (const std::string hit = checker.explain(cell.home); !hit.empty()) {
    out.rejected = "the arm at its home configuration collides (" + hit + ")";
    return out;
  }
  if (const std::string hit = checker.part_contact(); !hit.empty()) {
    out.rejected = "the part touches " + hit;
    return out;
  }
  std::int32_t wanted = 0;
  for (std::size_t i = 0; i < m; ++i) wanted += asked.empty() || asked[i];
  const Metric metric(cell);
  std::vector<double> swing(m, 0.0);
  std::atomic<std::int32_t> missed{0};
  std::atomic<bool> stop{false};
  tbb::parallel_for(std::size_t{0}, m, [&](std::size_t i) {
    if ((!asked.empty() && !asked[i]) || stop.load(std::memory_order_relaxed)) return;
    const Reach r = reach(checker, cell, options, part_pose, view.viewpoints[i], rays[i], search);
    if (r.ray < 0) {
      out.reasons[i] = r.reason;
      if (at_least > 0 && wanted - (missed.fetch_add(1) + 1) < at_least) stop = true;
      return;
    }
    out.angle[i] = rays[i].rays[static_cast<std::size_t>(r.ray)].angle_rad;
    swing[i] = metric(cell.home, r.nodes.front().q);
  });
  out.gave_up = stop.load();
  for (std::size_t i = 0; i < m; ++i) {
    if (out.angle[i] < 0.0) continue;
    ++out.reached;
    out.correction_rad += out.angle[i];
    out.swing_s += swing[i];
  }
  return out;
}

}  // namespace coverpath::detail
