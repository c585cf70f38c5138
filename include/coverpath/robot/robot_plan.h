#pragma once
//! \file robot_plan.h
//! The robot stage (paper §II-C, Algorithm 2): for every viewpoint a valid,
//! collision-free configuration as close as possible to the planned ray, the
//! best sequence of those configurations over a layered graph, collision-free
//! transitions between them, and a time-parameterised joint trajectory.

#include "coverpath/robot/cell.h"
#include "coverpath/robot/collision.h"
#include "coverpath/robot/robot_options.h"
#include "coverpath/robot/trajectory.h"
#include "coverpath/tour/coverage_tour.h"
#include "coverpath/view/viewpoints.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace coverpath {

enum class RobotStatus { kReachable, kCorrected, kUnrecoverable };
const char* to_string(RobotStatus status);

struct RobotViewpoint {
  std::int32_t cluster = 0;
  RobotStatus status = RobotStatus::kUnrecoverable;
  std::int32_t setup = -1;         //!< index into RobotPlan::setups of the setup that blows it (-1: none)
  std::int32_t candidate = -1;     //!< index in the candidate set of the ray used (0: the proxy normal)
  double ray_angle_rad = 0.0;      //!< between the used ray and the proxy normal
  Eigen::Vector3d chosen_direction = Eigen::Vector3d::Zero();  //!< jet direction, part frame
  Eigen::Vector3d chosen_position = Eigen::Vector3d::Zero();   //!< nozzle tip, part frame (m)
  Eigen::Isometry3d tcp_in_base = Eigen::Isometry3d::Identity();  //!< the planned TCP pose at the dwell
  Joints configuration;                   //!< at the dwell (set unless unrecoverable)
  double rotation_rad = 0.0;              //!< θ about the ray
  std::int32_t valid_configurations = 0;  //!< (θ, IK branch) pairs that passed, for the chosen ray
  std::string reason;                     //!< why it is unrecoverable
};

//! How the legs between viewpoints were found.
struct TransitionCounts {
  std::int32_t straight = 0, planned = 0, failed = 0;
  std::int32_t searched = 0;      //!< OMPL runs (successful or not)
  std::int32_t time_limited = 0;  //!< of those, ended by the wall-time safety net (then not reproducible)
  //! Legs (among straight and planned) that reached their viewpoint in
  //! another of its valid configurations than the sequence chose, which no leg reached.
  std::int32_t other_configuration = 0;
  //! Viewpoints dropped on the way and then placed between two other kept
  //! ones (or home) that the quick transitions join them to.
  std::int32_t reinserted = 0;
  //! Viewpoints dropped on the way in another setup and placed in this one's
  //! program the same way (this setup reaches them too).
  std::int32_t from_other_setup = 0;
  //! Of `reinserted` and `from_other_setup`, those no quick transition could
  //! place, which OMPL searches into or out of their place joined.
  std::int32_t inserted_by_search = 0;
  //! Legs (among the detours) that pass through the home configuration.
  std::int32_t via_home = 0;
  double search_seconds = 0.0;    //!< in OMPL
  TransitionCounts& operator+=(const TransitionCounts& o);
};

//! Where `part.position: auto` put one setup's part.
struct PlacementResult {
  bool searched = false;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  //!< the part's bottom centre, robot base frame
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();     //!< the cell's own position, for comparison
  std::int32_t reached = 0;        //!< the setup's viewpoints reached there
  std::int32_t start_reached = 0;  //!< and at the cell's own position
  std::int32_t evaluations = 0;
  double seconds = 0.0;
};

//! One pose of the part on its holder and the program that runs in it.
struct SetupPlan {
  Setup setup;
  Eigen::Isometry3d part_pose = Eigen::Isometry3d::Identity();  //!< part frame → robot base frame
  //! What the operator does before this setup's program, in words (the
  //! transform is part_pose, and relative_rotation from the previous setup).
  std::string instruction;
  Eigen::Matrix3d relative_rotation = Eigen::Matrix3d::Identity();  //!< base frame: this pose's rotation · the previous one's⁻¹
  PlacementResult placement;        //!< with `part.position: auto` (setup.offset_m then moves the part there)
  std::vector<std::int32_t> order;  //!< its kept clusters in execution order
  std::vector<TimedMove> moves;     //!< home → viewpoints (with dwells) → home, from t = 0
  TransitionCounts transitions;
  double execution_s = 0.0;  //!< the trajectory's duration, dwells included
  double rest_to_rest_s = 0.0;       //!< the same legs stopping at every waypoint (without blend_rad)
  std::int32_t blended_corners = 0;  //!< via-points (and with dwell_s 0 viewpoints) the motion blends through
  std::int32_t sharp_corners = 0;    //!< corners whose blend collided, so the motion stops there
  double dp_cost_s = 0.0;    //!< the sequence's moves by the time metric, detours priced (synchronised transition times)
  double tour_order_cost_s = 0.0;  //!< the same for the geodesic tour's order (the layered graph's optimum)
  double lower_bound_s = 0.0;      //!< no order of these configurations moves in less (joint_tour_lower_bound)
  double seconds_configurations = 0.0, seconds_sequence = 0.0, seconds_transitions = 0.0;
  double seconds_motion = 0.0;  //!< timing the program (blends checked and timed)
};

//! One pose `setups: auto` weighed.
struct SetupCandidate {
  Setup setup;
  std::int32_t reached = 0;     //!< viewpoints it reaches on its own
  double correction_rad = 0.0;  //!< the rays' summed correction over those
  bool chosen = false;
  std::string rejected;         //!< why it was left out before any viewpoint was tried ("" if it was not)
};

//! The choice of setups (with `setups: auto` or more than one setup).
struct SetupChoice {
  std::vector<SetupCandidate> candidates;
  std::int32_t reachable_by_any = 0;  //!< viewpoints some candidate reaches
  std::int32_t reached = 0;           //!< of those, by the chosen setups
  double seconds = 0.0;
};

struct RobotPlan {
  std::vector<RobotViewpoint> viewpoints;  //!< by cluster id
  //! One per setup, in execution order; exactly one without `setups` in the cell.
  std::vector<SetupPlan> setups;
  std::optional<SetupChoice> choice;       //!< how the setups were chosen, when there was a choice
  std::vector<std::int32_t> order;         //!< every setup's kept clusters, one setup after another
  std::int64_t reachable = 0, corrected = 0, unrecoverable = 0;
  TransitionCounts transitions;            //!< over all setups
  double execution_s = 0.0;  //!< all setups' trajectories, dwells included (not the operator's turns)
  double rest_to_rest_s = 0.0;  //!< summed over the setups (SetupPlan)
  std::int32_t blended_corners = 0, sharp_corners = 0;
  double blend_rad = 0.0;       //!< the options' blend_rad the motion was timed with
  double dp_cost_s = 0.0;    //!< summed over the setups
  double tour_order_cost_s = 0.0, lower_bound_s = 0.0;  //!< summed over the setups
  bool ordered_by_joint_time = false;  //!< RobotOptions::order_by_joint_time (else the tour's order)
  std::int64_t collision_checks = 0;
  double collision_seconds = 0.0;  //!< summed over threads
  double seconds_setups = 0.0;     //!< choosing the setups
  double seconds_placement = 0.0;  //!< searching where the part stands (`part.position: auto`)
  double seconds_configurations = 0.0, seconds_sequence = 0.0, seconds_transitions = 0.0, seconds = 0.0;
  double seconds_motion = 0.0;     //!< timing the programs
  std::vector<std::string> warnings;
};

using RobotProgress = std::function<void(double fraction)>;

//! The cell with the part placed in it: the cell plus its holder (sized to
//! the placement), the part's pose and the part in the robot base frame.
struct PlacedPart {
  Cell cell;
  Eigen::Isometry3d part_pose = Eigen::Isometry3d::Identity();
  TriMesh part_in_base;
};
PlacedPart place_part(const TriMesh& part, const Cell& cell);

//! The part holder of the cell's placement: a box from the table to 1 mm
//! below the part's bottom centre; none without a holder or for a part that
//! stands on the table.
std::optional<Obstacle> holder_obstacle(const Cell& cell);

//! The cell with its part holder added to the obstacles (sized by the
//! placement alone; place_part's cell).
Cell with_holder(const Cell& cell);

//! A warning when the part is larger across (its bounding box's diagonal)
//! than the arm reaches with the nozzle from its shoulder (|a2| + |a3| + d6 +
//! the tool): no pose lets the arm round it, much stays out of reach and the
//! transitions are cramped. Empty when the part fits.
std::string arm_reach_warning(const TriMesh& part, const Cell& cell);

//! Throws CellError when the arm at home collides with the placed part or the
//! cell, in the cell's placement and in every setup it lists (cheap; run it
//! before the expensive stages).
void check_cell(const TriMesh& part, const Cell& cell, const RobotOptions& options);

//! Runs the stage. `part` in the part's frame (metres); `view` and `tour`
//! from the earlier stages; `caster`, the view stage's ray caster of `part`
//! (built here when null). With `setups` in the cell, one program per setup
//! (docs/robot.md). Parallel over viewpoints; deterministic except where an
//! OMPL search hits its time limit.
RobotPlan plan_robot(const TriMesh& part, const ViewResult& view, const CoverageTour& tour, const Cell& cell,
                     const RobotOptions& options, const RobotProgress& progress = {},
                     const RayCaster* caster = nullptr);

//! A collision-free joint-space motion between two configurations.
struct Transition {
  bool found = false;
  bool planned = false;           //!< not the straight move (it is blocked)
  bool searched = false;          //!< OMPL was run (retract and home detours blocked too)
  double search_seconds = 0.0;
  bool time_limited = false;      //!< the search ran into cell.planner_time_s (see Cell)
  std::vector<Joints> waypoints;  //!< a → b, both included; every segment passes motion_free
};

//! The straight joint-space move when motion_free; else back off 8 cm along
//! the tool axis at both ends and cross over; else by way of home; else OMPL
//! RRTConnect with the same checker, simplified and re-checked
//! (options.planner_time_s, options.seed).
Transition plan_transition(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                           const Joints& a, const Joints& b);

//! The OMPL search alone (RRTConnect, greedy shortcutting, re-check), seeded.
Transition searched_transition(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                               const Joints& a, const Joints& b, std::uint64_t seed);

//! The TCP pose (z along the jet) → flange pose, for the cell's tool.
Eigen::Isometry3d flange_for_tcp(const Cell& cell, const Eigen::Isometry3d& tcp);

}  // namespace coverpath
