#include "coverpath/robot/robot_plan.h"

#include "coverpath/core/exceptions.h"
#include "detail/joint_planner.h"
#include "detail/layered_graph.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <numeric>
#include <optional>

namespace coverpath {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// One valid configuration of a viewpoint: a rotation about the ray and an IK branch.
struct Node {
  Joints q;
  double theta = 0.0;
};

// The time metric of the layered graph: the longest single-joint
// trapezoid (rest to rest under the speed and acceleration limits), a tight
// lower bound on the synchronised move's duration. Joints whose range spans
// more than a turn are compared by the shorter way round; unwrapping the
// chosen sequence afterwards picks the matching 2π-equivalents.
struct Metric {
  Joints speed, accel;
  std::array<bool, 6> wraps{};
  double joint_time(int j, double d) const {
    const double v = speed[j], a = accel[j];
    return d >= v * v / a ? d / v + v / a : 2.0 * std::sqrt(d / a);
  }
  double operator()(const Joints& a, const Joints& b) const {
    double worst = 0.0;
    for (int j = 0; j < 6; ++j) {
      double d = std::abs(b[j] - a[j]);
      if (wraps[j]) d = std::min(d, 2.0 * M_PI - std::fmod(d, 2.0 * M_PI));
      worst = std::max(worst, joint_time(j, d));
    }
    return worst;
  }
  double exact(const Joints& a, const Joints& b) const {
    double worst = 0.0;
    for (int j = 0; j < 6; ++j) worst = std::max(worst, joint_time(j, std::abs(b[j] - a[j])));
    return worst;
  }
};

// The 2π-equivalent of q inside the limits that is quickest to reach from `from`.
Joints nearest_equivalent(const UrModel& robot, const Metric& metric, const Joints& from, const Joints& q) {
  Joints best = q;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const Joints& e : limit_equivalents(robot, q)) {
    const double c = metric.exact(from, e);
    if (c < best_cost) {
      best_cost = c;
      best = e;
    }
  }
  return best;
}

// The configuration of the same IK branch with the TCP backed off along the
// tool axis by 8 cm (none when that pose is out of reach).
std::optional<Joints> retract(const Cell& cell, const Joints& q) {
  constexpr double kRetractM = 0.08;
  const Eigen::Isometry3d flange = forward_kinematics(cell.robot, q) * Eigen::Translation3d(0.0, 0.0, -kRetractM);
  std::optional<Joints> best;
  double best_d = 0.5;  // radians on the worst joint: more is another branch
  for (const Joints& s : inverse_kinematics(cell.robot, flange, q[5])) {
    for (const Joints& e : limit_equivalents(cell.robot, s)) {
      const double d = (e - q).cwiseAbs().maxCoeff();
      if (d < best_d) {
        best_d = d;
        best = e;
      }
    }
  }
  return best;
}

}  // namespace

const char* to_string(RobotStatus status) {
  switch (status) {
    case RobotStatus::kReachable: return "reachable";
    case RobotStatus::kCorrected: return "corrected";
    case RobotStatus::kUnrecoverable: return "unrecoverable";
  }
  return "?";
}

namespace {

// The transitions that need no search: straight, retract-cross-approach, or
// by way of home. Deterministic and thread-safe; found = false when all are blocked.
Transition quick_transition(const CollisionChecker& checker, const Cell& cell, const Joints& a, const Joints& b) {
  Transition out;
  auto chain_free = [&](const std::vector<Joints>& w) {
    for (std::size_t k = 1; k < w.size(); ++k)
      if (!checker.motion_free(w[k - 1], w[k])) return false;
    return true;
  };
  if (checker.motion_free(a, b)) {
    out.found = true;
    out.waypoints = {a, b};
    return out;
  }
  // The standoff is relaxed between viewpoints: back off along the tool
  // axis, cross over, and approach again; or pass by home. Cheap to test,
  // and what an operator would program; OMPL only when both are blocked.
  const std::optional<Joints> ra = retract(cell, a), rb = retract(cell, b);
  std::vector<std::vector<Joints>> tries;
  if (ra && rb) tries.push_back({a, *ra, *rb, b});
  tries.push_back({a, ra.value_or(a), cell.home, rb.value_or(b), b});
  for (auto& w : tries) {
    w.erase(std::unique(w.begin(), w.end(), [](const Joints& x, const Joints& y) { return (x - y).cwiseAbs().maxCoeff() < 1e-12; }),
            w.end());
    if (chain_free(w)) {
      out.found = true;
      out.planned = true;
      out.waypoints = std::move(w);
      return out;
    }
  }
  return out;
}

}  // namespace

Transition searched_transition(const CollisionChecker& checker, const Cell& cell, const Joints& a, const Joints& b,
                               std::uint64_t seed) {
  Transition out;
  out.planned = true;
  out.searched = true;
  detail::JointPlan p = detail::plan_joint_motion(checker, cell.robot, a, b, cell.check_step_rad, cell.planner_range_rad,
                                                  cell.planner_time_s, seed);
  out.found = p.solved;
  out.search_seconds = p.seconds;
  out.time_limited = p.time_limited;
  out.waypoints = std::move(p.waypoints);
  return out;
}

Transition plan_transition(const CollisionChecker& checker, const Cell& cell, const Joints& a, const Joints& b) {
  Transition out = quick_transition(checker, cell, a, b);
  return out.found ? out : searched_transition(checker, cell, a, b, cell.seed);
}

Eigen::Isometry3d flange_for_tcp(const Cell& cell, const Eigen::Isometry3d& tcp) {
  return tcp * Eigen::Translation3d(0.0, 0.0, -cell.tool.length_m);
}

Cell with_holder(const Cell& given_cell) {
  Cell cell = given_cell;
  if (cell.holder && cell.part_position_m.z() > 1e-3) {
    Obstacle holder;
    holder.name = "holder";
    holder.size = Eigen::Vector3d(cell.holder_size_m.x(), cell.holder_size_m.y(), cell.part_position_m.z() - 1e-3);
    holder.pose.translation() = Eigen::Vector3d(cell.part_position_m.x(), cell.part_position_m.y(), 0.5 * holder.size.z());
    cell.obstacles.push_back(holder);
  }
  return cell;
}

PlacedPart place_part(const TriMesh& part, const Cell& given_cell) {
  PlacedPart placed;
  placed.cell = with_holder(given_cell);
  placed.part_pose = placed.cell.part_pose(part);
  Vertices moved = (part.vertices() * placed.part_pose.linear().transpose()).rowwise() +
                   placed.part_pose.translation().transpose();
  placed.part_in_base = TriMesh(moved, part.faces());
  return placed;
}

void check_home(const CollisionChecker& checker, const Cell& cell, const TriMesh& part) {
  if (const std::string hit = checker.explain(cell.home); !hit.empty()) {
    const Eigen::Vector3d size = part.bounding_box().sizes();
    char dims[96];
    std::snprintf(dims, sizeof dims, "%.3g x %.3g x %.3g m", size.x(), size.y(), size.z());
    throw CellError((cell.source.empty() ? std::string("the default cell") : cell.source.string()) +
                    ": the arm at its home configuration collides (" + hit + ") with the part placed as the cell says "
                    "(the part is " + dims + "; check --units); set 'home' or 'part.position' in a cell file");
  }
}

void check_cell(const TriMesh& part, bool part_closed, const Cell& cell) {
  const PlacedPart placed = place_part(part, cell);
  const CollisionChecker checker(placed.cell, placed.part_in_base, part_closed);
  check_home(checker, placed.cell, part);
}

RobotPlan plan_robot(const TriMesh& part, bool part_closed, const ViewResult& view, const CoverageTour& tour,
                     const Cell& given_cell, const RobotProgress& progress) {
  const auto start = Clock::now();
  RobotPlan plan;
  const PlacedPart placed = place_part(part, given_cell);
  const Cell& cell = placed.cell;
  plan.part_pose = placed.part_pose;
  const CollisionChecker checker(cell, placed.part_in_base, part_closed);
  check_home(checker, cell, part);
  const RayCaster caster(part);  // self-occlusion of candidate rays, in the part frame
  const double offset = 1e-6 * part.diagonal();

  // Algorithm 2, lines 1–7: per viewpoint the first valid ray in the
  // candidates' order, with all its valid (θ, IK) configurations.
  const std::size_t m = view.viewpoints.size();
  plan.viewpoints.resize(m);
  std::vector<std::vector<Node>> nodes(m);
  std::atomic<std::size_t> done{0};
  const auto t_cfg = Clock::now();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, m, 1), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Viewpoint& v = view.viewpoints[i];
      RobotViewpoint& r = plan.viewpoints[i];
      r.cluster = v.cluster;
      const Eigen::Vector3d face_normal = v.face >= 0 ? part.normal(v.face) : v.normal;
      const double standoff = (v.position - v.surface_point).norm();  // r_s, or a fill-in shot's shorter one
      const Eigen::Vector3d from = v.surface_point + offset * face_normal;
      const Eigen::Matrix3d align = frame_with_z(v.normal);  // AlignCR about the proxy normal
      bool any_clear = false, any_ik = false, any_tool_hit = false;
      for (std::size_t k = 0; k < view.candidates.directions.size() && nodes[i].empty(); ++k) {
        const Eigen::Vector3d ray = k == 0 ? v.normal.normalized() : Eigen::Vector3d(align * view.candidates.directions[k]);
        const double angle = std::acos(std::clamp(ray.dot(v.normal.normalized()), -1.0, 1.0));
        if (angle > cell.theta_r_rad + 1e-12) continue;
        if (caster.occluded(from, ray, 0.0, standoff)) continue;
        any_clear = true;
        const Eigen::Vector3d tip = v.surface_point + standoff * ray;
        const Eigen::Matrix3d base_frame = frame_with_z(-ray);
        // The flange, in the robot base frame, for the TCP at the tip rotated by θ about the jet.
        auto flange_at = [&](double theta) {
          Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
          tcp.linear() = base_frame * Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
          tcp.translation() = tip;
          return flange_for_tcp(cell, plan.part_pose * tcp);
        };
        // The nozzle's own position decides for every θ and branch at once.
        if (checker.tool_in_collision(flange_at(0.0))) {
          any_tool_hit = true;
          continue;
        }
        for (int step = 0; step < cell.rotation_steps; ++step) {
          const double theta = 2.0 * M_PI * step / cell.rotation_steps;
          for (const Joints& q : inverse_kinematics(cell.robot, flange_at(theta))) {
            any_ik = true;
            if (!checker.in_collision(q)) nodes[i].push_back({q, theta});
          }
        }
        if (!nodes[i].empty()) {
          r.status = k == 0 ? RobotStatus::kReachable : RobotStatus::kCorrected;
          r.candidate = static_cast<std::int32_t>(k);
          r.ray_angle_rad = angle;
          r.chosen_direction = -ray;
          r.chosen_position = tip;
          r.valid_configurations = static_cast<std::int32_t>(nodes[i].size());
        }
      }
      if (nodes[i].empty()) {
        r.reason = !any_clear               ? "every candidate ray within theta_r is occluded by the part"
                   : !any_ik && any_tool_hit ? "the nozzle collides on every clear ray that it does not leave out of reach"
                   : !any_ik                 ? "no clear ray has an inverse-kinematics solution (out of reach)"
                                             : "every inverse-kinematics solution of every clear ray collides";
      }
      if (progress) progress(0.7 * static_cast<double>(++done) / static_cast<double>(m));
    }
  });
  plan.seconds_configurations = since(t_cfg);

  // ComputeOptCfg: the layered graph in tour order, solved exactly: an open
  // path as it is, a closed tour over every rotation (where home goes in).
  const auto t_seq = Clock::now();
  Metric metric;
  for (int j = 0; j < 6; ++j) {
    metric.speed[j] = cell.robot.max_velocity[j] * cell.speed_scale;
    metric.accel[j] = cell.robot.max_acceleration[j] * cell.speed_scale;
    metric.wraps[j] = cell.robot.upper[j] - cell.robot.lower[j] > 2.0 * M_PI + 1e-9;
  }
  std::vector<std::int32_t> kept;  // cluster ids with nodes, in tour order
  for (const std::int32_t c : tour.order) {
    if (!nodes[static_cast<std::size_t>(c)].empty()) kept.push_back(c);
  }
  const std::size_t n_kept = kept.size();
  detail::LayeredGraph graph;
  graph.sizes.resize(n_kept);
  graph.home.resize(n_kept);
  graph.step.resize(n_kept);
  tbb::parallel_for(std::size_t{0}, n_kept, [&](std::size_t k) {
    const auto& here = nodes[kept[k]];
    const auto& next = nodes[kept[(k + 1) % n_kept]];
    graph.sizes[k] = static_cast<std::int32_t>(here.size());
    for (const Node& a : here) graph.home[k].push_back(metric(cell.home, a.q));
    graph.step[k].reserve(here.size() * next.size());
    for (const Node& a : here)
      for (const Node& b : next) graph.step[k].push_back(metric(a.q, b.q));
  });
  const detail::Route route = n_kept == 0 ? detail::Route{} : tour.closed ? detail::best_cycle(graph) : detail::best_path(graph);
  struct Chosen {
    std::int32_t cluster;
    std::int32_t node;
  };
  std::vector<Chosen> best;
  for (std::size_t k = 0; k < n_kept; ++k) {
    const std::size_t layer = (static_cast<std::size_t>(route.first_layer) + k) % n_kept;
    best.push_back({kept[layer], route.node[layer]});
  }
  plan.dp_cost_s = route.cost;
  plan.seconds_sequence = since(t_seq);

  // Configurations in execution order, unwrapped to the nearest equivalents.
  std::vector<std::int32_t> order;
  std::vector<Joints> configs;
  Joints previous = cell.home;
  for (const auto& [c, chosen] : best) {
    const Node& nd = nodes[c][chosen];
    const Joints q = nearest_equivalent(cell.robot, metric, previous, nd.q);
    RobotViewpoint& r = plan.viewpoints[c];
    r.configuration = q;
    r.rotation_rad = nd.theta;
    r.tcp_in_base = forward_kinematics(cell.robot, q) * Eigen::Translation3d(0.0, 0.0, cell.tool.length_m);
    order.push_back(c);
    configs.push_back(q);
    previous = q;
  }

  // Transitions: the straight joint-space move when it is free, else OMPL.
  const auto t_tr = Clock::now();
  std::vector<std::vector<Joints>> legs;  // waypoints of each leg, home → ... → home
  std::vector<std::int32_t> final_order;
  Joints at = cell.home;
  // The legs of the planned order, in parallel: the quick transitions, then
  // OMPL for the blocked ones (each search seeded by its leg, so the result
  // does not depend on the threads). A viewpoint dropped later changes the
  // legs around it; those are planned on the spot.
  std::vector<Transition> legs_planned(order.size() + 1);
  auto leg_end = [&](std::size_t k, bool from) -> const Joints& {
    if (from) return k == 0 ? cell.home : configs[k - 1];
    return k == order.size() ? cell.home : configs[k];
  };
  tbb::parallel_for(std::size_t{0}, legs_planned.size(), [&](std::size_t k) {
    legs_planned[k] = quick_transition(checker, cell, leg_end(k, true), leg_end(k, false));
  });
  // The searches vary a thousandfold in cost and come in runs (a hard corner
  // of the part), so they go to the threads one at a time.
  std::vector<std::size_t> blocked;
  for (std::size_t k = 0; k < legs_planned.size(); ++k)
    if (!legs_planned[k].found) blocked.push_back(k);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocked.size(), 1), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const std::size_t k = blocked[i];
      legs_planned[k] = searched_transition(checker, cell, leg_end(k, true), leg_end(k, false), cell.seed + k);
    }
  }, tbb::simple_partitioner());
  bool on_plan = true;  // `at` is the planned predecessor (no viewpoint dropped since)
  auto connect = [&](std::size_t k, const Joints& a, const Joints& b, std::vector<Joints>& waypoints) {
    Transition tr;
    if (on_plan) {
      tr = legs_planned[k];
    } else {
      tr = quick_transition(checker, cell, a, b);
      if (!tr.found) tr = searched_transition(checker, cell, a, b, cell.seed + 1000003 * (k + 1));
    }
    if (tr.searched) {
      ++plan.transitions_searched;
      plan.searches_time_limited += tr.time_limited;
      plan.seconds_search += tr.search_seconds;
    }
    if (!tr.found) return false;
    ++(tr.planned ? plan.transitions_planned : plan.transitions_straight);
    waypoints = std::move(tr.waypoints);
    return true;
  };
  for (std::size_t k = 0; k < order.size(); ++k) {
    std::vector<Joints> waypoints;
    if (connect(k, at, configs[k], waypoints)) {
      legs.push_back(std::move(waypoints));
      final_order.push_back(order[k]);
      at = configs[k];
      on_plan = true;
    } else {
      on_plan = false;
      ++plan.transitions_failed;
      RobotViewpoint& r = plan.viewpoints[order[k]];
      r.status = RobotStatus::kUnrecoverable;
      r.reason = "no collision-free transition to it was found";
      r.configuration.setZero();
    }
    if (progress) progress(0.7 + 0.3 * static_cast<double>(k + 1) / static_cast<double>(order.size() + 1));
  }
  {
    std::vector<Joints> waypoints;
    if (connect(order.size(), at, cell.home, waypoints)) {
      legs.push_back(std::move(waypoints));
    } else {
      ++plan.transitions_failed;
      plan.warnings.push_back("no collision-free way back to the home configuration was found; the trajectory ends "
                              "at the last viewpoint");
    }
  }
  plan.order = final_order;
  plan.seconds_transitions = since(t_tr);

  // Timing: a synchronised trapezoid per segment, a dwell at each viewpoint.
  const Joints v_max = cell.robot.max_velocity * cell.speed_scale, a_max = cell.robot.max_acceleration * cell.speed_scale;
  double t = 0.0;
  for (std::size_t leg = 0; leg < legs.size(); ++leg) {
    for (std::size_t w = 1; w < legs[leg].size(); ++w) {
      TimedMove move = time_move(legs[leg][w - 1], legs[leg][w], v_max, a_max, t);
      t += move.duration_s;
      plan.moves.push_back(move);
    }
    if (leg < final_order.size()) {
      TimedMove dwell;
      dwell.from = dwell.to = legs[leg].back();
      dwell.start_s = t;
      dwell.duration_s = cell.dwell_s;
      dwell.viewpoint = final_order[leg];
      t += cell.dwell_s;
      plan.moves.push_back(dwell);
    }
  }
  plan.execution_s = t;
  for (const RobotViewpoint& r : plan.viewpoints) {
    plan.reachable += r.status == RobotStatus::kReachable;
    plan.corrected += r.status == RobotStatus::kCorrected;
    plan.unrecoverable += r.status == RobotStatus::kUnrecoverable;
  }
  if (plan.unrecoverable > 0) {
    plan.warnings.push_back(std::to_string(plan.unrecoverable) + " of " + std::to_string(m) +
                            " viewpoints are unrecoverable and left out (see viewpoints.json 'reason')");
  }
  if (plan.searches_time_limited > 0) {
    plan.warnings.push_back(std::to_string(plan.searches_time_limited) + " motion search(es) ran into the cell's " +
                            "planner_time_s safety net before their check budget: this plan may differ from a run " +
                            "on a less busy machine; raise planner_time_s for a reproducible plan");
  }
  plan.collision_checks = checker.checks();
  plan.collision_seconds = checker.seconds();
  plan.seconds = since(start);
  if (progress) progress(1.0);
  return plan;
}

}  // namespace coverpath
