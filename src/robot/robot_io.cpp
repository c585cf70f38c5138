#include "coverpath/robot/robot_io.h"

#include "coverpath/robot/setups.h"
#include "coverpath/tour/tsp.h"

#include <cstdio>

namespace coverpath {
namespace {

Json joints_json(const Joints& q) { return Json(std::vector<double>(q.data(), q.data() + q.size())); }

Json pose_json(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  return {{"position", json_vec3(t.translation())}, {"quaternion_xyzw", Json::array({q.x(), q.y(), q.z(), q.w()})}};
}

Json transitions_json(const TransitionCounts& t) {
  return {{"straight", t.straight}, {"detour", t.planned},           {"failed", t.failed},
          {"ompl_runs", t.searched}, {"ompl_time_limited", t.time_limited}, {"ompl_seconds", t.search_seconds},
          {"other_configuration", t.other_configuration}, {"reinserted", t.reinserted},
          {"from_other_setup", t.from_other_setup},
          {"inserted_by_search", t.inserted_by_search}, {"via_home", t.via_home}};
}

// How the viewpoints were ordered, and how far from the bound the order is.
template <typename Plan>
Json sequence_json(const Plan& p, bool joint_time) {
  return {{"method", joint_time ? "joint_time" : "tour_order"},
          {"cost_s", p.dp_cost_s},
          {"tour_order_cost_s", p.tour_order_cost_s},
          {"lower_bound_s", p.lower_bound_s},
          {"gap_pct", p.lower_bound_s > 0.0 ? gap_to_bound_pct(p.dp_cost_s, p.lower_bound_s) : 0.0}};
}

// How the motion was timed: blended time-optimal paths, against stopping at every waypoint.
template <typename Plan>
Json motion_json(const Plan& p, double blend_rad) {
  return {{"method", blend_rad > 0.0 ? "time_optimal_blended" : "rest_to_rest"},
          {"blend_rad", blend_rad},
          {"blended_corners", p.blended_corners},
          {"sharp_corners", p.sharp_corners},
          {"rest_to_rest_s", p.rest_to_rest_s}};
}

// One setup's trajectory_msgs/JointTrajectory, with its dwells.
Json trajectory_json(const SetupPlan& setup, const Cell& cell) {
  Json j;
  j["header"] = {{"frame_id", "base"}};
  j["joint_names"] = cell.robot.joint_names();
  Json points = Json::array();
  for (const auto& [t, s] : trajectory_points(setup)) {
    points.push_back({{"positions", joints_json(s.position)},
                      {"velocities", joints_json(s.velocity)},
                      {"accelerations", joints_json(s.acceleration)},
                      {"time_from_start", t}});
  }
  j["points"] = std::move(points);
  j["robot"] = cell.robot.name;
  j["duration_s"] = setup.execution_s;
  Json dwells = Json::array();
  for (const TimedMove& m : setup.moves) {
    if (m.viewpoint >= 0) dwells.push_back({{"cluster", m.viewpoint}, {"start_s", m.start_s}, {"duration_s", m.duration_s}});
  }
  j["dwells"] = std::move(dwells);
  return j;
}

std::string toolpath_poses(const SetupPlan& setup, const RobotPlan& plan, const char* indent) {
  std::string out;
  char buffer[256];
  for (const std::int32_t c : setup.order) {
    const Eigen::Isometry3d& t = plan.viewpoints[static_cast<std::size_t>(c)].tcp_in_base;
    const Eigen::Quaterniond q(t.linear());
    std::snprintf(buffer, sizeof buffer, "%s- {cluster: %d, pose: [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f, %.9f]}\n", indent,
                  c, t.translation().x(), t.translation().y(), t.translation().z(), q.w(), q.x(), q.y(), q.z());
    out += buffer;
  }
  return out;
}

std::string yaml_quoted(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) out += ch == '"' ? std::string("\\\"") : ch == '\\' ? std::string("\\\\") : std::string(1, ch);
  return out + "\"";
}

}  // namespace

bool uses_setups(const Cell& cell) {
  return !cell.setups.empty() || cell.setup_search.enabled || cell.placement.enabled;
}

std::vector<TrajectoryPoint> trajectory_points(const SetupPlan& setup) {
  std::vector<TrajectoryPoint> points;
  for (const double t : sample_times(setup.moves, kTrajectoryPointGapS)) points.push_back({t, sample(setup.moves, t)});
  return points;
}

Json trajectory_to_json(const RobotPlan& plan, const Cell& cell) {
  if (!uses_setups(cell)) return trajectory_json(plan.setups.front(), cell);
  Json j;
  j["robot"] = cell.robot.name;
  j["duration_s"] = plan.execution_s;
  Json setups = Json::array();
  for (std::size_t s = 0; s < plan.setups.size(); ++s) {
    const SetupPlan& sp = plan.setups[s];
    setups.push_back({{"setup", s},
                      {"label", sp.setup.label},
                      {"instruction", sp.instruction},
                      {"part_pose_in_base", pose_json(sp.part_pose)},
                      {"trajectory", trajectory_json(sp, cell)}});
  }
  j["setups"] = std::move(setups);
  return j;
}

std::string trajectory_csv(const RobotPlan& plan, const Cell& cell) {
  const bool several = uses_setups(cell);
  std::string out = several ? "setup,time_s" : "time_s";
  for (const std::string& name : cell.robot.joint_names()) out += "," + name;
  out += "\n";
  char buffer[64];
  for (std::size_t setup = 0; setup < plan.setups.size(); ++setup) {
    for (const auto& [t, s] : trajectory_points(plan.setups[setup])) {
      if (several) out += std::to_string(setup) + ",";
      std::snprintf(buffer, sizeof buffer, "%.6f", t);
      out += buffer;
      for (Eigen::Index k = 0; k < s.position.size(); ++k) {
        std::snprintf(buffer, sizeof buffer, ",%.9f", s.position[k]);
        out += buffer;
      }
      out += "\n";
    }
  }
  return out;
}

std::string toolpath_yaml(const RobotPlan& plan, const Cell& cell) {
  if (!uses_setups(cell)) {
    return "# coverpath toolpath.yaml: TCP poses at the viewpoints in execution order,\n"
           "# in the robot base frame: x y z (m) qw qx qy qz.\n"
           "frame_id: base\nposes:\n" +
           toolpath_poses(plan.setups.front(), plan, "  ");
  }
  std::string out =
      "# coverpath toolpath.yaml: per setup, the operator's instruction, the part's\n"
      "# pose and the TCP poses at its viewpoints in execution order, in the robot\n"
      "# base frame: x y z (m) qw qx qy qz.\n"
      "frame_id: base\nsetups:\n";
  char buffer[256];
  for (std::size_t s = 0; s < plan.setups.size(); ++s) {
    const SetupPlan& sp = plan.setups[s];
    const Eigen::Quaterniond q(sp.part_pose.linear());
    const Eigen::Vector3d& p = sp.part_pose.translation();
    out += "  - setup: " + std::to_string(s) + "\n    instruction: " + yaml_quoted(sp.instruction) + "\n";
    std::snprintf(buffer, sizeof buffer, "    part_pose: [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f, %.9f]\n", p.x(), p.y(), p.z(),
                  q.w(), q.x(), q.y(), q.z());
    out += buffer;
    out += sp.order.empty() ? "    poses: []\n" : "    poses:\n" + toolpath_poses(sp, plan, "      ");
  }
  return out;
}

void add_robot_to_viewpoints(Json& viewpoints, const RobotPlan& plan, const Cell& cell) {
  const bool several = uses_setups(cell);
  for (auto& v : viewpoints["viewpoints"]) {
    const RobotViewpoint& r = plan.viewpoints[v["cluster"].get<std::size_t>()];
    // The robot's verdict replaces the view stage's, which stays as view_status.
    v["view_status"] = v["status"];
    v["status"] = to_string(r.status);
    if (r.status != RobotStatus::kUnrecoverable) {
      if (several) v["setup"] = r.setup;
      v["chosen_direction"] = json_vec3(r.chosen_direction);
      v["chosen_position"] = json_vec3(r.chosen_position);
      v["chosen_candidate"] = r.candidate;
      v["chosen_ray_angle_rad"] = r.ray_angle_rad;
      v["rotation_rad"] = r.rotation_rad;
      v["configuration"] = joints_json(r.configuration);
      v["valid_configurations"] = r.valid_configurations;
    } else {
      v["reason"] = r.reason;
    }
  }
  viewpoints["robot_counts"] = {{"reachable", plan.reachable}, {"corrected", plan.corrected}, {"unrecoverable", plan.unrecoverable}};
}

Json robot_report(const RobotPlan& plan, const Cell& cell) {
  Json j = {{"robot", cell.robot.name},
            {"cell", cell.source.empty() ? std::string("default") : cell.source.string()},
            {"part_pose_in_base", pose_json(plan.setups.front().part_pose)},
            {"reachable", plan.reachable},
            {"corrected", plan.corrected},
            {"unrecoverable", plan.unrecoverable},
            {"kept_viewpoints", plan.order.size()},
            {"transitions", transitions_json(plan.transitions)},
            {"sequence_cost_s", plan.dp_cost_s},
            {"sequence", sequence_json(plan, plan.ordered_by_joint_time)},
            {"execution_s", plan.execution_s},
            {"motion", motion_json(plan, plan.blend_rad)},
            {"collision_checks", plan.collision_checks},
            {"collision_seconds", plan.collision_seconds},
            {"checks_per_second", plan.collision_seconds > 0 ? plan.collision_checks / plan.collision_seconds : 0.0},
            {"planning_seconds", {{"configurations", plan.seconds_configurations}, {"sequence", plan.seconds_sequence},
                                  {"transitions", plan.seconds_transitions}, {"motion", plan.seconds_motion},
                                  {"total", plan.seconds}}},
            {"warnings", plan.warnings}};
  if (!uses_setups(cell)) return j;
  j["planning_seconds"]["setups"] = plan.seconds_setups;
  j["planning_seconds"]["placement"] = plan.seconds_placement;
  Json setups = Json::array();
  for (std::size_t s = 0; s < plan.setups.size(); ++s) {
    const SetupPlan& sp = plan.setups[s];
    std::int64_t reachable = 0, corrected = 0;
    for (const RobotViewpoint& r : plan.viewpoints) {
      if (r.setup != static_cast<std::int32_t>(s)) continue;
      reachable += r.status == RobotStatus::kReachable;
      corrected += r.status == RobotStatus::kCorrected;
    }
    setups.push_back({{"setup", s},
                      {"label", sp.setup.label},
                      {"rpy_rad", json_vec3(sp.setup.rpy_rad)},
                      {"offset_m", json_vec3(sp.setup.offset_m)},
                      {"tipping_angle_rad", sp.setup.tipping_angle_rad},
                      {"instruction", sp.instruction},
                      {"part_pose_in_base", pose_json(sp.part_pose)},
                      {"rotation_from_previous_rpy_rad", json_vec3(rpy_of(sp.relative_rotation))},
                      {"reachable", reachable},
                      {"corrected", corrected},
                      {"kept_viewpoints", sp.order.size()},
                      {"transitions", transitions_json(sp.transitions)},
                      {"sequence_cost_s", sp.dp_cost_s},
                      {"sequence", sequence_json(sp, plan.ordered_by_joint_time)},
                      {"execution_s", sp.execution_s},
                      {"motion", motion_json(sp, plan.blend_rad)},
                      {"planning_seconds", {{"configurations", sp.seconds_configurations},
                                            {"sequence", sp.seconds_sequence},
                                            {"transitions", sp.seconds_transitions},
                                            {"motion", sp.seconds_motion}}}});
    if (sp.placement.searched) {
      const PlacementResult& p = sp.placement;
      setups.back()["placement"] = {{"position_m", json_vec3(p.position_m)},
                                    {"cell_position_m", json_vec3(p.start_m)},
                                    {"reached", p.reached},
                                    {"reached_at_cell_position", p.start_reached},
                                    {"evaluations", p.evaluations},
                                    {"seconds", p.seconds}};
    }
  }
  j["setups"] = std::move(setups);
  if (plan.choice) {
    Json candidates = Json::array();
    for (const SetupCandidate& c : plan.choice->candidates) {
      candidates.push_back({{"label", c.setup.label},
                            {"rpy_rad", json_vec3(c.setup.rpy_rad)},
                            {"reached", c.reached},
                            {"correction_rad", c.correction_rad},
                            {"chosen", c.chosen},
                            {"rejected", c.rejected}});
    }
    j["setup_choice"] = {{"auto", cell.setup_search.enabled},
                         {"candidates", std::move(candidates)},
                         {"reachable_by_any", plan.choice->reachable_by_any},
                         {"reached", plan.choice->reached},
                         {"seconds", plan.choice->seconds}};
  }
  return j;
}

}  // namespace coverpath
