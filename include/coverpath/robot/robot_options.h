#pragma once
//! \file robot_options.h
//! How the robot stage plans, apart from the physical cell it plans for
//! (cell.h): the ray-correction cap, the rotations tried, how finely motions
//! are checked, the motion search's settings and its seed. A cell file may
//! set them too (read_cell_file); every angle in radians.

#include <cstdint>

namespace coverpath {

struct RobotOptions {
  double theta_r_rad = 1.0471975511965976;  //!< largest angle between a used ray and the proxy normal
  int rotation_steps = 12;                  //!< I in eq. 9: rotations tried about each ray (without free_roll)
  //! The nozzle is round about its axis (the cell's tool is a cylinder on
  //! the flange axis, and the wrist's links are round too), so a rotation θ
  //! about the jet turns joint 6 and nothing else: the same joints 1–5, the
  //! same collisions and the same jet for every θ. The planner then solves
  //! one rotation per ray and holds joint 6 at its home angle through the
  //! whole program (θ follows from it). false: the paper's I = rotation_steps
  //! discrete rotations, each a node of the layered graph that joint 6 moves between.
  bool free_roll = true;
  //! Reorder the viewpoints by the arm's joint time (a generalised TSP over
  //! their configurations, seeded by the geodesic tour and improved by local
  //! search, legs found blocked priced at their detours). false: the
  //! geodesic tour's order, as the paper's Algorithm 2.
  bool order_by_joint_time = true;
  //! How far (joint space, Euclidean) the motion may cut a via-point's
  //! corner: a detour's via-points are blended into a time-optimal path
  //! (Kunz & Stilman's circular blends, TOPP-RA timing), each blend checked
  //! like a motion and kept sharp where it collides. With dwell_s 0 the
  //! nozzle also passes the viewpoints without stopping, the blends there
  //! going exactly through them. 0: rest to rest at every waypoint.
  double blend_rad = 0.05;
  double check_step_rad = 0.0174532925199433;  //!< collision checks along motions: at most 1° per joint
  //! Wall-time safety net per OMPL search. A search ends by its budget of
  //! collision checks, the same on every machine; this net only stops one
  //! on a machine so slow or busy that the budget takes longer, and the plan
  //! then warns that it may differ between runs.
  double planner_time_s = 30.0;
  //! OMPL's RRTConnect range: the longest motion one step of a search tries.
  //! Its own default (a fifth of the joint space's diagonal, 6 rad for a
  //! UR) rarely fits between the part and the table; searches that get in
  //! and out of a tight corner need steps this short. 0: OMPL's default.
  double planner_range_rad = 1.5;
  //! Collision checks one OMPL search may spend before it gives up: what
  //! ends a failing search, the same on every machine. The Bunny's and the
  //! printed parts' searches that succeed take at most 14,000; a cell
  //! tighter than these may need more, at the cost of every failing leg.
  int planner_checks = 20000;
  //! OMPL searches the whole plan may spend placing the viewpoints that no
  //! quick transition fits in anywhere (into and out of the cheapest few
  //! places in each setup that reaches them). A count, not a time, so the
  //! plan is the same on every machine; 0 leaves them out unsearched.
  int insertion_searches = 96;
  std::uint64_t seed = 1;
  //! The part is watertight, so a body wholly inside it collides too (the
  //! inside test needs a closed surface). run_plan sets it from the mesh report.
  bool part_closed = false;
};

}  // namespace coverpath
