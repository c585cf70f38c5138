// The robot stage as a whole: which setups, then per setup Algorithm 2's
// configurations, the sequence, the transitions and the timing (each in its
// own file: configurations.cpp, sequence.cpp, transitions.cpp,
// trajectory.cpp, setups.cpp).

#include "coverpath/robot/robot_plan.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/robot/setups.h"
#include "detail/configurations.h"
#include "detail/joint_tour.h"
#include "detail/motion.h"
#include "detail/placement.h"
#include "detail/sequence.h"
#include "detail/transitions.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>

namespace coverpath {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string cell_name(const Cell& cell) {
  return cell.source.empty() ? std::string("the default cell") : cell.source.string();
}

using detail::placement;
using detail::Placement;

// "(the part is X x Y x Z m; check --units)", for errors about where it stands.
std::string part_size_hint(const TriMesh& part) {
  const Eigen::Vector3d size = part.bounding_box().sizes();
  char text[128];
  std::snprintf(text, sizeof text, " (the part is %.3g x %.3g x %.3g m; check --units)", size.x(), size.y(), size.z());
  return text;
}

// The home collision as a CellError naming the cell (and the setup when
// there are several).
void check_home(const CollisionChecker& checker, const Cell& cell, const TriMesh& part, const std::string& setup) {
  const std::string hit = checker.explain(cell.home);
  if (hit.empty()) return;
  const std::string other = hit.substr(hit.find(" / ") + 3);
  if (other != "part" && other != "inside part") {
    const bool own = other == "nozzle" ||
                     std::any_of(cell.links.begin(), cell.links.end(), [&](const LinkCapsule& c) { return c.name == other; });
    throw CellError(cell_name(cell) + ": the arm at its home configuration collides (" + hit + "): " +
                    (own ? "its own links touch; set 'home' to a configuration where the " + cell.robot.name + " is clear of itself"
                         : "set 'home' to a configuration clear of '" + other + "', or move it") +
                    " in a cell file");
  }
  throw CellError(cell_name(cell) + ": the arm at its home configuration collides (" + hit + ") with the part placed as " +
                  (setup.empty() ? std::string("the cell says") : setup + " says") + part_size_hint(part) +
                  "; set 'home' or 'part.position' in a cell file");
}

// The setups the cell asks for without a choice: its own placement, or the
// one it lists.
Setup single_setup(const Cell& cell) {
  if (!cell.setups.empty()) return cell.setups.front();
  Setup s;
  s.rpy_rad = cell.part_rpy_rad;
  s.label = "as the cell places it";
  return s;
}

// The setups to plan when there is a choice (a list, or `auto`), and which
// viewpoint each one blows: the one that corrects its ray the least.
struct SetupAssignment {
  std::vector<Setup> setups;
  std::vector<std::int32_t> setup_of;  // per viewpoint, index into setups (-1: none reaches it)
  std::vector<std::string> reasons;    // per viewpoint none reaches
  std::vector<std::vector<std::uint8_t>> reaches;  // per setup, per viewpoint: reached in that setup
  std::optional<SetupChoice> choice;
  std::int64_t checks = 0;
  double check_seconds = 0.0;
};

SetupAssignment assign_setups(const TriMesh& part, const std::shared_ptr<const PartModel>& model, const Cell& given_cell,
                         const RobotOptions& options, const ViewResult& view,
                         const std::vector<detail::ViewpointRays>& rays, const RobotProgress& progress) {
  const std::size_t m = view.viewpoints.size();
  SetupAssignment out;
  out.setup_of.assign(m, -1);
  out.reasons.assign(m, std::string());
  std::vector<std::string> reasons(m);  // from the first candidate weighed
  const auto t_choice = Clock::now();
  SetupChoice choice;
  const std::vector<Setup> candidates = given_cell.setup_search.enabled
                                            ? setup_candidates(part, options.part_closed, given_cell)
                                            : given_cell.setups;
  std::vector<std::vector<double>> angle(candidates.size(), std::vector<double>(m, -1.0));
  // Two passes: every candidate with a third of the rotations (what is found
  // then is reachable), then the full search in every candidate for what
  // the first pass found nowhere. With the free roll there is one rotation,
  // and one pass.
  bool have_reasons = false;
  std::vector<std::uint8_t> nowhere;
  for (const detail::Search pass : {detail::Search::kCoarse, detail::Search::kFirst}) {
    if (pass == detail::Search::kFirst && options.free_roll) break;  // one rotation: the coarse pass was the full one
    if (pass == detail::Search::kFirst) {
      nowhere.assign(m, 1);
      for (std::size_t i = 0; i < m; ++i)
        for (std::size_t c = 0; c < candidates.size(); ++c) nowhere[i] = nowhere[i] && angle[c][i] < 0.0;
      if (std::find(nowhere.begin(), nowhere.end(), 1) == nowhere.end()) break;
    }
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (pass == detail::Search::kCoarse) {
        choice.candidates.emplace_back();
        choice.candidates.back().setup = candidates[c];
      }
      SetupCandidate& record = choice.candidates[c];
      if (!record.rejected.empty()) continue;
      const Placement placed = placement(part, given_cell.in_setup(candidates[c]));
      const CollisionChecker checker(placed.cell, model, placed.part_pose, options);
      const detail::PoseReach r = detail::reach_in_pose(checker, placed.cell, options, placed.part_pose, view, rays,
                                                        pass == detail::Search::kCoarse ? std::vector<std::uint8_t>{}
                                                                                        : nowhere,
                                                        0, pass);
      record.rejected = r.rejected;
      if (r.rejected.empty()) {
        for (std::size_t i = 0; i < m; ++i) {
          if (r.angle[i] < 0.0) continue;
          angle[c][i] = r.angle[i];
          ++record.reached;
          record.correction_rad += r.angle[i];
        }
        // The first candidate weighed gives the reasons; the full pass fills in what it leaves blank.
        for (std::size_t i = 0; i < m; ++i) {
          if (!have_reasons || (pass == detail::Search::kFirst && reasons[i].empty())) reasons[i] = r.reasons[i];
        }
        have_reasons = true;
      }
      out.checks += checker.checks();
      out.check_seconds += checker.seconds();
      if (progress) {
        const bool coarse = pass == detail::Search::kCoarse;  // 80 % of the work, then the rest
        progress((coarse ? 0.0 : 0.8) + (coarse ? 0.8 : 0.2) * static_cast<double>(c + 1) / static_cast<double>(candidates.size()));
      }
    }
  }
  std::vector<std::int32_t> chosen;
  if (given_cell.setup_search.enabled) {
    chosen = choose_setups(angle, given_cell.setup_search.max_setups);
    // Nothing reached anywhere: keep a pose the arm can at least stand in.
    if (chosen.size() == 1 && !choice.candidates[static_cast<std::size_t>(chosen[0])].rejected.empty()) {
      for (std::size_t c = 0; c < candidates.size(); ++c) {
        if (choice.candidates[c].rejected.empty()) {
          chosen = {static_cast<std::int32_t>(c)};
          break;
        }
      }
    }
  } else {
    for (std::size_t c = 0; c < candidates.size(); ++c) chosen.push_back(static_cast<std::int32_t>(c));
  }
  for (const std::int32_t c : chosen) {
    choice.candidates[static_cast<std::size_t>(c)].chosen = true;
    out.setups.push_back(candidates[static_cast<std::size_t>(c)]);
  }
  // Each viewpoint to the chosen setup that corrects its ray the least.
  out.reaches.assign(chosen.size(), std::vector<std::uint8_t>(m, 0));
  for (std::size_t s = 0; s < chosen.size(); ++s)
    for (std::size_t i = 0; i < m; ++i) out.reaches[s][i] = angle[static_cast<std::size_t>(chosen[s])][i] >= 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    out.setup_of[i] = -1;
    double best = 0.0;
    bool anywhere = false;
    for (std::size_t s = 0; s < chosen.size(); ++s) {
      const double a = angle[static_cast<std::size_t>(chosen[s])][i];
      if (a >= 0.0 && (out.setup_of[i] < 0 || a < best)) {
        out.setup_of[i] = static_cast<std::int32_t>(s);
        best = a;
      }
    }
    for (std::size_t c = 0; c < candidates.size(); ++c) anywhere = anywhere || angle[c][i] >= 0.0;
    choice.reachable_by_any += anywhere;
    choice.reached += out.setup_of[i] >= 0;
    if (out.setup_of[i] < 0) {
      out.reasons[i] =
          (reasons[i].empty() ? std::string("no setup reaches it") : reasons[i]) +
          (anywhere ? " (the setups kept do not reach it)" : " (in every setup weighed)");
    }
  }
  choice.seconds = since(t_choice);
  out.choice = std::move(choice);
  return out;
}

// The tour-order sequence reordered by joint time: the legs found blocked
// priced at their detours, and again while new ones turn up; each leg a
// later pass would add is screened on a coarse grid before the move is
// taken. From the tour's order and from its reverse (the same cost, another
// descent), the better of the two local optima; the second run knows the
// legs the first checked.
detail::Sequence joint_time_sequence(const CollisionChecker& checker, const Cell& cell, const RobotOptions& options,
                                     const detail::Sequence& seed, const std::vector<std::vector<detail::Node>>& nodes) {
  detail::LegPrices prices;
  detail::price_legs(checker, cell, seed, prices);
  const detail::Metric metric(cell);
  prices.free = [&](const Joints& a, const Joints& b) {
    return checker.motion_free(a, detail::nearest_equivalent(cell.robot, metric, a, b), 4.0 * options.check_step_rad);
  };
  const auto price = [&](const detail::Sequence& s) { return detail::price_legs(checker, cell, s, prices); };
  const std::vector<std::int32_t> order(seed.order.rbegin(), seed.order.rend()), node(seed.node.rbegin(), seed.node.rend());
  const detail::Sequence reversed = detail::unwrapped_sequence(cell, order, node, nodes, seed.cost);
  detail::Sequence forward = detail::order_by_joint_time(cell, seed, nodes, prices, price).sequence;
  detail::Sequence backward = detail::order_by_joint_time(cell, reversed, nodes, prices, price).sequence;
  forward.cost = detail::priced_cost(cell, forward, nodes, prices);
  backward.cost = detail::priced_cost(cell, backward, nodes, prices);
  return backward.cost < forward.cost ? backward : forward;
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

TransitionCounts& TransitionCounts::operator+=(const TransitionCounts& o) {
  straight += o.straight;
  planned += o.planned;
  failed += o.failed;
  searched += o.searched;
  time_limited += o.time_limited;
  other_configuration += o.other_configuration;
  reinserted += o.reinserted;
  from_other_setup += o.from_other_setup;
  inserted_by_search += o.inserted_by_search;
  via_home += o.via_home;
  search_seconds += o.search_seconds;
  return *this;
}

Eigen::Isometry3d flange_for_tcp(const Cell& cell, const Eigen::Isometry3d& tcp) {
  return tcp * Eigen::Translation3d(0.0, 0.0, -cell.tool.length_m);
}

std::optional<Obstacle> holder_obstacle(const Cell& cell) {
  if (!cell.holder || cell.part_position_m.z() <= 1e-3) return std::nullopt;
  Obstacle holder;
  holder.name = "holder";
  holder.size = Eigen::Vector3d(cell.holder_size_m.x(), cell.holder_size_m.y(), cell.part_position_m.z() - 1e-3);
  holder.pose.translation() = Eigen::Vector3d(cell.part_position_m.x(), cell.part_position_m.y(), 0.5 * holder.size.z());
  return holder;
}

Cell with_holder(const Cell& given_cell) {
  Cell cell = given_cell;
  if (std::optional<Obstacle> holder = holder_obstacle(cell)) cell.obstacles.push_back(std::move(*holder));
  return cell;
}

PlacedPart place_part(const TriMesh& part, const Cell& given_cell) {
  PlacedPart placed;
  Placement p = placement(part, given_cell);
  placed.cell = std::move(p.cell);
  placed.part_pose = p.part_pose;
  Vertices moved = (part.vertices() * placed.part_pose.linear().transpose()).rowwise() +
                   placed.part_pose.translation().transpose();
  placed.part_in_base = TriMesh(moved, part.faces());
  return placed;
}

std::string arm_reach_warning(const TriMesh& part, const Cell& cell) {
  const double across = part.bounding_box().diagonal().norm();
  const double reach = arm_reach(cell.robot) + cell.tool.length_m;
  if (!(across > reach)) return {};
  char text[400];
  std::snprintf(text, sizeof text,
                "the part is %.3g m across, more than the %s reaches with the nozzle (%.3g m): no pose lets the arm "
                "round it, so much of it stays out of reach; check --units, or plan with a larger arm ('robot: ur10e' "
                "in a cell file)",
                across, cell.robot.name.c_str(), reach);
  return text;
}

void check_cell(const TriMesh& part, const Cell& cell, const RobotOptions& options) {
  // `auto` starts from the cell's own placement, which must be free too: a
  // part the arm cannot clear where the cell puts it is refused before any
  // work (most often a part in the wrong units), not planned in some pose
  // the arm stands clear of but hardly reaches.
  const bool several = cell.setups.size() > 1;
  std::vector<Setup> setups = cell.setups;
  if (setups.empty()) setups.push_back(single_setup(cell));
  const auto model = std::make_shared<const PartModel>(part, options.part_closed);  // once for every setup
  for (const Setup& s : setups) {
    const Placement placed = placement(part, cell.in_setup(s));
    const CollisionChecker checker(placed.cell, model, placed.part_pose, options);
    const std::string setup = several || !cell.setups.empty() ? "'" + s.label + "'" : "";
    check_home(checker, placed.cell, part, setup);
    if (const std::string hit = checker.part_contact(); !hit.empty()) {
      throw CellError(cell_name(placed.cell) + ": the part placed as " + (setup.empty() ? "the cell" : setup) +
                      " says touches " + hit + part_size_hint(part) + "; move it with 'part.position' in a cell file");
    }
  }
}

RobotPlan plan_robot(const TriMesh& part, const ViewResult& view, const CoverageTour& tour, const Cell& given_cell,
                     const RobotOptions& options, const RobotProgress& progress, const RayCaster* given_caster) {
  const auto start = Clock::now();
  RobotPlan plan;
  if (std::string w = arm_reach_warning(part, given_cell); !w.empty()) plan.warnings.push_back(std::move(w));
  std::optional<RayCaster> own_caster;
  const RayCaster& caster = given_caster ? *given_caster : own_caster.emplace(part);
  const std::size_t m = view.viewpoints.size();
  plan.viewpoints.resize(m);
  for (std::size_t i = 0; i < m; ++i) plan.viewpoints[i].cluster = view.viewpoints[i].cluster;
  auto report = [&](double f) {
    if (progress) progress(std::min(1.0, f));
  };

  // The rays each viewpoint may use, clear of the part: the same in every setup.
  const auto t_rays = Clock::now();
  std::vector<detail::ViewpointRays> rays(m);
  tbb::parallel_for(std::size_t{0}, m, [&](std::size_t i) {
    rays[i] = detail::usable_rays(part, caster, view.candidates, view.viewpoints[i], options.theta_r_rad);
  });
  const double seconds_rays = since(t_rays);

  // Which setups, and which viewpoint each one blows.
  const bool choosing = given_cell.setup_search.enabled || given_cell.setups.size() > 1;
  std::vector<Setup> setups;
  std::vector<std::int32_t> setup_of(m, 0);  // per viewpoint, the setup that plans it (-1: none reaches it)
  std::vector<std::vector<std::uint8_t>> reaches;  // per setup, per viewpoint: reached there
  double share = 0.0;                       // of the progress, taken by the choice
  // With several setups or a placement search: the part's structures, built once.
  std::shared_ptr<const PartModel> model;
  if (choosing || given_cell.placement.enabled) model = std::make_shared<const PartModel>(part, options.part_closed);
  if (!choosing) {
    setups.push_back(single_setup(given_cell));
  } else {
    share = 0.4;
    SetupAssignment a = assign_setups(part, model, given_cell, options, view, rays, [&](double f) { report(share * f); });
    setups = std::move(a.setups);
    setup_of = std::move(a.setup_of);
    reaches = std::move(a.reaches);
    for (std::size_t i = 0; i < m; ++i)
      if (setup_of[i] < 0) plan.viewpoints[i].reason = std::move(a.reasons[i]);
    plan.collision_checks += a.checks;
    plan.collision_seconds += a.check_seconds;
    plan.seconds_setups = a.choice->seconds;
    plan.choice = std::move(a.choice);
  }

  // `part.position: auto`: each setup's part where the arm reaches its viewpoints best.
  std::vector<PlacementResult> placements(setups.size());
  if (given_cell.placement.enabled) {
    const auto t_place = Clock::now();
    for (std::size_t s = 0; s < setups.size(); ++s) {
      std::vector<std::uint8_t> asked(m, 0);
      for (std::size_t i = 0; i < m; ++i) asked[i] = setup_of[i] == static_cast<std::int32_t>(s);
      placements[s] = detail::search_placement(part, model, given_cell.in_setup(setups[s]), options, view, rays, asked);
      setups[s].offset_m += placements[s].position_m - placements[s].start_m;
    }
    plan.seconds_placement = since(t_place);
  }

  // Per setup: configurations, sequence and transitions; then the
  // viewpoints one setup dropped on the way offered to the others; then timing.
  struct SetupWork {
    Placement placed;                   // the setup's cell and the part's pose in it
    std::optional<PlacedPart> moved;    // one setup: the part moved into the base frame
    std::unique_ptr<CollisionChecker> checker;
    std::vector<std::vector<detail::Node>> nodes;  // per viewpoint, its valid configurations here
    detail::Legs legs;
    std::map<std::int32_t, detail::Reach> foreign;  // viewpoints of other setups this one reaches too, as `reach` found them
    double seconds_configurations = 0.0, seconds_sequence = 0.0, seconds_transitions = 0.0, dp_cost_s = 0.0;
    double tour_order_cost_s = 0.0, lower_bound_s = 0.0;
  };
  std::vector<SetupWork> work(setups.size());
  // A viewpoint's ray in setup s, as `reach` found it.
  auto take_ray = [&](std::size_t i, std::size_t s, const detail::Reach& found) {
    RobotViewpoint& r = plan.viewpoints[i];
    const ViewRay& ray = rays[i].rays[static_cast<std::size_t>(found.ray)];
    r.setup = static_cast<std::int32_t>(s);
    r.status = ray.candidate == 0 ? RobotStatus::kReachable : RobotStatus::kCorrected;
    r.candidate = ray.candidate;
    r.ray_angle_rad = ray.angle_rad;
    r.chosen_direction = -ray.ray;
    r.chosen_position = view.viewpoints[i].surface_point + rays[i].standoff_m * ray.ray;
    r.valid_configurations = static_cast<std::int32_t>(found.nodes.size());
    r.reason.clear();
  };
  // Its configuration, its rotation about the ray and the nozzle tip there.
  auto configure = [&](const Cell& cell, std::int32_t c, const Joints& q, double theta) {
    RobotViewpoint& r = plan.viewpoints[static_cast<std::size_t>(c)];
    r.configuration = q;
    r.rotation_rad = theta;
    r.tcp_in_base = forward_kinematics(cell.robot, q) * Eigen::Translation3d(0.0, 0.0, cell.tool.length_m);
  };
  const double per_setup = (1.0 - share) / static_cast<double>(setups.size());
  for (std::size_t s = 0; s < setups.size(); ++s) {
    const double base = share + per_setup * static_cast<double>(s);
    SetupWork& w = work[s];
    // One setup: the part moved into the base frame, as it always was; with
    // several, the one model of the part, placed in each.
    const Cell setup_cell = given_cell.in_setup(setups[s]);
    if (!model) w.moved = place_part(part, setup_cell);
    w.placed = w.moved ? Placement{w.moved->cell, w.moved->part_pose} : placement(part, setup_cell);
    const Cell& cell = w.placed.cell;
    w.checker = model ? std::make_unique<CollisionChecker>(cell, model, w.placed.part_pose, options)
                      : std::make_unique<CollisionChecker>(cell, w.moved->part_in_base, options);
    const CollisionChecker& checker = *w.checker;
    check_home(checker, cell, part, choosing || !given_cell.setups.empty() ? "'" + setups[s].label + "'" : "");

    // Algorithm 2, lines 1–7: per viewpoint the first valid ray in the
    // candidates' order, with all its valid (θ, IK) configurations.
    // In two waves over the setup's viewpoints in tour order: every other
    // one, then the rest, whose inverse kinematics (a numeric arm's) starts
    // from the configurations found for their tour neighbours, so that the
    // sequence's choices lie near each other. The same for any thread count.
    const auto t_cfg = Clock::now();
    w.nodes.resize(m);
    std::vector<std::size_t> in_tour;
    std::vector<char> listed(m, 0);
    for (const std::int32_t c : tour.order) {
      const auto i = static_cast<std::size_t>(c);
      if (i < m && !listed[i] && setup_of[i] == static_cast<std::int32_t>(s)) in_tour.push_back(i);
      if (i < m) listed[i] = 1;
    }
    for (std::size_t i = 0; i < m; ++i) {
      if (!listed[i] && setup_of[i] == static_cast<std::int32_t>(s)) in_tour.push_back(i);  // none today
    }
    std::atomic<std::size_t> done{0};
    for (const std::size_t wave : {std::size_t{0}, std::size_t{1}}) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, in_tour.size(), 1), [&](const auto& range) {
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
          if (k % 2 != wave) continue;
          const std::size_t i = in_tour[k];
          std::vector<Joints> seeds;
          if (wave == 1 && cell.robot.numeric()) {
            for (const std::size_t n : {k - 1, k + 1}) {
              if (n < in_tour.size() && !w.nodes[in_tour[n]].empty()) seeds.push_back(w.nodes[in_tour[n]].front().q);
            }
          }
          detail::Reach found = detail::reach(checker, cell, options, w.placed.part_pose, view.viewpoints[i], rays[i],
                                              detail::Search::kAll, seeds);
          if (found.ray < 0) {
            plan.viewpoints[i].reason = found.reason;
          } else {
            take_ray(i, s, found);
            w.nodes[i] = std::move(found.nodes);
          }
          if (progress) report(base + per_setup * 0.7 * static_cast<double>(++done) / static_cast<double>(m));
        }
      });
    }
    w.seconds_configurations = since(t_cfg) + (s == 0 ? seconds_rays : 0.0);

    // ComputeOptCfg: the layered graph in tour order, solved exactly.
    const auto t_seq = Clock::now();
    std::vector<std::int32_t> kept;
    for (const std::int32_t c : tour.order) {
      if (!w.nodes[static_cast<std::size_t>(c)].empty()) kept.push_back(c);
    }
    detail::Sequence seq = detail::sequence_configurations(cell, kept, w.nodes, tour.closed);
    w.tour_order_cost_s = seq.cost;
    if (options.order_by_joint_time) {
      seq = joint_time_sequence(checker, cell, options, seq, w.nodes);
      w.lower_bound_s = detail::joint_tour_lower_bound(cell, kept, w.nodes, seq.cost);
    }
    for (std::size_t k = 0; k < seq.order.size(); ++k) configure(cell, seq.order[k], seq.configs[k], seq.thetas[k]);
    w.dp_cost_s = seq.cost;
    w.seconds_sequence = since(t_seq);

    const auto t_tr = Clock::now();
    w.legs = detail::connect_legs(checker, cell, options, seq, w.nodes,
                                  [&](double f) { report(base + per_setup * (0.7 + 0.3 * f)); });
    w.seconds_transitions = since(t_tr);
  }

  // Viewpoint c, dropped in setup s, now placed in setup t's program (reached
  // there as `foreign` holds it when t is another setup).
  auto placed = [&](std::int32_t c, std::size_t s, std::size_t t) {
    detail::Legs& from = work[s].legs;
    from.dropped.erase(std::find(from.dropped.begin(), from.dropped.end(), c));
    --from.counts.failed;
    SetupWork& w = work[t];
    if (t == s) {
      ++w.legs.counts.reinserted;
    } else {
      ++w.legs.counts.from_other_setup;
      take_ray(static_cast<std::size_t>(c), t, w.foreign.at(c));
    }
  };

  // A viewpoint dropped on the way in one setup may fit into another's
  // program that reaches it: its configurations there, then the same
  // insertion between two kept neighbours (or home). Setups in order, the
  // viewpoints in their setup's drop order: the same plan for any threads.
  if (work.size() > 1) {
    for (std::size_t t = 0; t < work.size(); ++t) {
      const auto t_other = Clock::now();
      SetupWork& w = work[t];
      std::vector<std::int32_t> offered;
      for (std::size_t s = 0; s < work.size(); ++s) {
        if (s == t) continue;
        for (const std::int32_t c : work[s].legs.dropped)
          if (reaches[t][static_cast<std::size_t>(c)]) offered.push_back(c);
      }
      if (offered.empty()) continue;
      std::vector<detail::Reach> found(offered.size());
      tbb::parallel_for(std::size_t{0}, offered.size(), [&](std::size_t k) {
        const auto i = static_cast<std::size_t>(offered[k]);
        found[k] = detail::reach(*w.checker, w.placed.cell, options, w.placed.part_pose, view.viewpoints[i], rays[i],
                                 detail::Search::kAll);
      });
      std::vector<std::int32_t> which;
      for (std::size_t k = 0; k < offered.size(); ++k) {
        if (found[k].ray < 0) continue;
        w.nodes[static_cast<std::size_t>(offered[k])] = found[k].nodes;
        which.push_back(offered[k]);
        w.foreign.emplace(offered[k], found[k]);
      }
      const std::vector<std::int32_t> left = detail::insert_viewpoints(*w.checker, w.placed.cell, w.nodes, which, w.legs);
      for (const std::int32_t c : which) {
        if (std::find(left.begin(), left.end(), c) != left.end()) continue;
        placed(c, static_cast<std::size_t>(plan.viewpoints[static_cast<std::size_t>(c)].setup), t);
      }
      w.seconds_transitions += since(t_other);
    }
  }

  // What no quick transition fits in anywhere: OMPL searches into and out of
  // the cheapest few places, in its own setup and then in each other that
  // reaches it, while the plan's budget of searches lasts. Viewpoints in
  // their setup's drop order, each try seeded by the viewpoint: the same
  // plan for any threads.
  int search_budget = options.insertion_searches;
  for (std::size_t s = 0; s < work.size() && search_budget >= 2; ++s) {
    const std::vector<std::int32_t> dropped = work[s].legs.dropped;
    for (const std::int32_t c : dropped) {
      const auto i = static_cast<std::size_t>(c);
      const std::uint64_t seed = options.seed + 7919 * (i + 1);
      for (std::size_t k = 0; k < work.size() && search_budget >= 2; ++k) {
        const std::size_t t = (s + k) % work.size();  // its own setup first
        SetupWork& w = work[t];
        if (t != s && !w.foreign.count(c)) continue;
        const auto t_search = Clock::now();
        const detail::InsertionSearch search{options, seed + 101 * t, search_budget};
        const bool fits = detail::insert_viewpoints(*w.checker, w.placed.cell, w.nodes, {c}, w.legs, &search).empty();
        w.seconds_transitions += since(t_search);
        if (!fits) continue;
        placed(c, s, t);
        ++w.legs.counts.inserted_by_search;
        break;
      }
    }
  }

  // Per setup: what the legs reached, then timing.
  for (std::size_t s = 0; s < setups.size(); ++s) {
    SetupWork& w = work[s];
    const Cell& cell = w.placed.cell;
    const Eigen::Isometry3d* previous_pose = s > 0 ? &plan.setups[s - 1].part_pose : nullptr;
    const std::string warn_prefix = setups.size() > 1 ? "setup " + std::to_string(s + 1) + ": " : "";
    detail::Legs& legs = w.legs;
    SetupPlan sp;
    sp.setup = setups[s];
    sp.placement = placements[s];
    sp.part_pose = w.placed.part_pose;
    sp.seconds_configurations = w.seconds_configurations;
    sp.seconds_sequence = w.seconds_sequence;
    sp.dp_cost_s = w.dp_cost_s;
    sp.tour_order_cost_s = w.tour_order_cost_s;
    sp.lower_bound_s = w.lower_bound_s;
    for (std::size_t k = 0; k < legs.order.size(); ++k) {  // reached in another of its configurations
      const std::int32_t c = legs.order[k];
      if (legs.node[k] >= 0) {
        configure(cell, c, legs.configs[k], w.nodes[static_cast<std::size_t>(c)][static_cast<std::size_t>(legs.node[k])].theta);
      }
    }
    for (const std::int32_t c : legs.dropped) {
      RobotViewpoint& r = plan.viewpoints[static_cast<std::size_t>(c)];
      r.status = RobotStatus::kUnrecoverable;
      r.setup = -1;
      r.reason = "no collision-free transition to it was found";
      r.configuration.setZero();
    }
    if (legs.gave_up_searching) {
      plan.warnings.push_back(warn_prefix + "motion searches failed 8 times in a row after a viewpoint was dropped; the rest of "
                              "the sequence was connected without searching, and what that could not reach is left out");
    }
    if (!legs.back_home) {
      plan.warnings.push_back(warn_prefix + "no collision-free way back to the home configuration was found; the trajectory ends "
                              "at the last viewpoint");
    }
    sp.order = std::move(legs.order);
    sp.transitions = legs.counts;
    for (const std::vector<Joints>& leg : legs.waypoints) {
      sp.transitions.via_home += leg.size() > 2 && std::any_of(leg.begin() + 1, leg.end() - 1, [&](const Joints& q) {
        return (q - cell.home).cwiseAbs().maxCoeff() < 1e-12;
      });
    }
    sp.seconds_transitions = w.seconds_transitions;
    const auto t_motion = Clock::now();
    detail::TimedProgram timed = detail::time_blended(*w.checker, cell, options, legs.waypoints, sp.order);
    sp.seconds_motion = since(t_motion);
    sp.moves = std::move(timed.moves);
    sp.rest_to_rest_s = timed.rest_to_rest_s;
    sp.blended_corners = timed.blended;
    sp.sharp_corners = timed.kept_sharp;
    sp.execution_s = sp.moves.empty() ? 0.0 : sp.moves.back().start_s + sp.moves.back().duration_s;
    sp.instruction = setup_instruction(s, sp.setup, sp.part_pose, previous_pose);
    if (sp.placement.searched) {
      char where[160];
      std::snprintf(where, sizeof where, " Stand the holder with the part's bounding-box bottom centre at (%.3f, %.3f, %.3f) m "
                    "in the robot base frame.", cell.part_position_m.x(), cell.part_position_m.y(), cell.part_position_m.z());
      sp.instruction += where;
    }
    if (previous_pose) sp.relative_rotation = sp.part_pose.linear() * previous_pose->linear().transpose();
    plan.collision_checks += w.checker->checks();
    plan.collision_seconds += w.checker->seconds();
    plan.setups.push_back(std::move(sp));
  }

  for (const SetupPlan& sp : plan.setups) {
    plan.order.insert(plan.order.end(), sp.order.begin(), sp.order.end());
    plan.transitions += sp.transitions;
    plan.execution_s += sp.execution_s;
    plan.rest_to_rest_s += sp.rest_to_rest_s;
    plan.blended_corners += sp.blended_corners;
    plan.sharp_corners += sp.sharp_corners;
    plan.dp_cost_s += sp.dp_cost_s;
    plan.tour_order_cost_s += sp.tour_order_cost_s;
    plan.lower_bound_s += sp.lower_bound_s;
    plan.seconds_configurations += sp.seconds_configurations;
    plan.seconds_sequence += sp.seconds_sequence;
    plan.seconds_transitions += sp.seconds_transitions;
    plan.seconds_motion += sp.seconds_motion;
  }
  for (const RobotViewpoint& r : plan.viewpoints) {
    plan.reachable += r.status == RobotStatus::kReachable;
    plan.corrected += r.status == RobotStatus::kCorrected;
    plan.unrecoverable += r.status == RobotStatus::kUnrecoverable;
  }
  if (plan.unrecoverable > 0) {
    plan.warnings.push_back(std::to_string(plan.unrecoverable) + " of " + std::to_string(m) +
                            " viewpoints are unrecoverable and left out (see viewpoints.json 'reason')");
  }
  if (plan.transitions.time_limited > 0) {
    plan.warnings.push_back(std::to_string(plan.transitions.time_limited) + " motion search(es) ran into the " +
                            "planner_time_s safety net before their check budget: this plan may differ from a run " +
                            "on a less busy machine; raise planner_time_s for a reproducible plan");
  }
  plan.ordered_by_joint_time = options.order_by_joint_time;
  plan.blend_rad = options.blend_rad;
  plan.seconds = since(start);
  report(1.0);
  return plan;
}

}  // namespace coverpath
