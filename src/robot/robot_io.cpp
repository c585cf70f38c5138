#include "coverpath/robot/robot_io.h"

#include <cstdio>

namespace coverpath {
namespace {

Json joints_json(const Joints& q) { return Json::array({q[0], q[1], q[2], q[3], q[4], q[5]}); }

Json pose_json(const Eigen::Isometry3d& t) {
  const Eigen::Quaterniond q(t.linear());
  return {{"position", json_vec3(t.translation())}, {"quaternion_xyzw", Json::array({q.x(), q.y(), q.z(), q.w()})}};
}

}  // namespace

const std::array<const char*, 6>& ur_joint_names() {
  static const std::array<const char*, 6> names{"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                                "wrist_1_joint",      "wrist_2_joint",       "wrist_3_joint"};
  return names;
}

std::vector<TrajectoryPoint> trajectory_points(const RobotPlan& plan) {
  std::vector<TrajectoryPoint> points;
  for (const double t : sample_times(plan.moves, kTrajectoryPointGapS)) points.push_back({t, sample(plan.moves, t)});
  return points;
}

Json trajectory_to_json(const RobotPlan& plan, const Cell& cell) {
  Json j;
  j["header"] = {{"frame_id", "base"}};
  j["joint_names"] = ur_joint_names();
  Json points = Json::array();
  for (const auto& [t, s] : trajectory_points(plan)) {
    points.push_back({{"positions", joints_json(s.position)},
                      {"velocities", joints_json(s.velocity)},
                      {"accelerations", joints_json(s.acceleration)},
                      {"time_from_start", t}});
  }
  j["points"] = std::move(points);
  j["robot"] = cell.robot.name;
  j["duration_s"] = plan.execution_s;
  Json dwells = Json::array();
  for (const TimedMove& m : plan.moves) {
    if (m.viewpoint >= 0) dwells.push_back({{"cluster", m.viewpoint}, {"start_s", m.start_s}, {"duration_s", m.duration_s}});
  }
  j["dwells"] = std::move(dwells);
  return j;
}

std::string trajectory_csv(const RobotPlan& plan) {
  std::string out = "time_s";
  for (const char* name : ur_joint_names()) out += std::string(",") + name;
  out += "\n";
  char buffer[64];
  for (const auto& [t, s] : trajectory_points(plan)) {
    std::snprintf(buffer, sizeof buffer, "%.6f", t);
    out += buffer;
    for (int k = 0; k < 6; ++k) {
      std::snprintf(buffer, sizeof buffer, ",%.9f", s.position[k]);
      out += buffer;
    }
    out += "\n";
  }
  return out;
}

std::string toolpath_yaml(const RobotPlan& plan) {
  std::string out =
      "# coverpath toolpath.yaml: TCP poses at the viewpoints in execution order,\n"
      "# in the robot base frame: x y z (m) qw qx qy qz.\n"
      "frame_id: base\nposes:\n";
  char buffer[256];
  for (const std::int32_t c : plan.order) {
    const Eigen::Isometry3d& t = plan.viewpoints[c].tcp_in_base;
    const Eigen::Quaterniond q(t.linear());
    std::snprintf(buffer, sizeof buffer, "  - {cluster: %d, pose: [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f, %.9f]}\n", c,
                  t.translation().x(), t.translation().y(), t.translation().z(), q.w(), q.x(), q.y(), q.z());
    out += buffer;
  }
  return out;
}

void add_robot_to_viewpoints(Json& viewpoints, const RobotPlan& plan) {
  for (auto& v : viewpoints["viewpoints"]) {
    const RobotViewpoint& r = plan.viewpoints[v["cluster"].get<std::size_t>()];
    // The robot's verdict replaces the view stage's, which stays as view_status.
    v["view_status"] = v["status"];
    v["status"] = to_string(r.status);
    if (r.status != RobotStatus::kUnrecoverable) {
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
  return {{"robot", cell.robot.name},
          {"cell", cell.source.empty() ? std::string("default") : cell.source.string()},
          {"part_pose_in_base", pose_json(plan.part_pose)},
          {"reachable", plan.reachable},
          {"corrected", plan.corrected},
          {"unrecoverable", plan.unrecoverable},
          {"kept_viewpoints", plan.order.size()},
          {"transitions", {{"straight", plan.transitions_straight}, {"detour", plan.transitions_planned},
                           {"failed", plan.transitions_failed}, {"ompl_runs", plan.transitions_searched},
                           {"ompl_time_limited", plan.searches_time_limited},
                           {"ompl_seconds", plan.seconds_search}}},
          {"sequence_cost_s", plan.dp_cost_s},
          {"execution_s", plan.execution_s},
          {"collision_checks", plan.collision_checks},
          {"collision_seconds", plan.collision_seconds},
          {"checks_per_second", plan.collision_seconds > 0 ? plan.collision_checks / plan.collision_seconds : 0.0},
          {"planning_seconds", {{"configurations", plan.seconds_configurations}, {"sequence", plan.seconds_sequence},
                                {"transitions", plan.seconds_transitions}, {"total", plan.seconds}}},
          {"warnings", plan.warnings}};
}

}  // namespace coverpath
