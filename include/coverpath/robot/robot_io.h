#pragma once
//! \file robot_io.h
//! The robot artifacts (docs/artifacts.md): trajectory.json (a ROS
//! trajectory_msgs/JointTrajectory, or one per setup), trajectory.csv,
//! toolpath.yaml, and the robot keys merged into viewpoints.json. A cell
//! without `setups` gives the one-setup forms; with `setups` (a list or
//! `auto`), every file says which setup each part belongs to.

#include "coverpath/io/json.h"
#include "coverpath/robot/robot_plan.h"

#include <string>
#include <vector>

namespace coverpath {

//! Time between published trajectory points at most (s).
inline constexpr double kTrajectoryPointGapS = 0.1;

//! The published points of a setup's trajectory: its moves sampled at
//! sample_times(moves, kTrajectoryPointGapS).
struct TrajectoryPoint {
  double time_s = 0.0;
  JointState state;
};
std::vector<TrajectoryPoint> trajectory_points(const SetupPlan& setup);

//! True when the artifacts take the several-setups form: the cell lists
//! `setups`, or says `setups: auto` or `part.position: auto`.
bool uses_setups(const Cell& cell);

Json trajectory_to_json(const RobotPlan& plan, const Cell& cell);
std::string trajectory_csv(const RobotPlan& plan, const Cell& cell);
//! Per kept viewpoint in execution order: `x y z qw qx qy qz` of the TCP in
//! the robot base frame (noether-style tool path); per setup with setups.
std::string toolpath_yaml(const RobotPlan& plan, const Cell& cell);
//! Adds the robot keys to each viewpoint of a viewpoints.json object.
void add_robot_to_viewpoints(Json& viewpoints, const RobotPlan& plan, const Cell& cell);
//! The `robot` section of report.json.
Json robot_report(const RobotPlan& plan, const Cell& cell);

}  // namespace coverpath
