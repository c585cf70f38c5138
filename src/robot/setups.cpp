#include "coverpath/robot/setups.h"

#include "coverpath/view/viewpoints.h"
#include "detail/convex_hull.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

namespace coverpath {
namespace {

std::string vec_text(const Eigen::Vector3d& v, const char* format = "%.3f") {
  std::string out = "(";
  char buffer[32];
  for (int k = 0; k < 3; ++k) {
    std::snprintf(buffer, sizeof buffer, format, std::abs(v[k]) < 5e-4 ? 0.0 : v[k]);
    out += (k ? ", " : "") + std::string(buffer);
  }
  return out + ")";
}

double degrees(double rad) { return rad * 180.0 / M_PI; }

// The convex polygon of 2-D points, counter-clockwise (Andrew's monotone chain).
std::vector<Eigen::Vector2d> convex_polygon(std::vector<Eigen::Vector2d> p) {
  if (p.size() < 3) return {};
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
  return hull;
}

}  // namespace

Eigen::Vector3d centre_of_mass(const TriMesh& part, bool closed) {
  const Eigen::Vector3d origin = part.bounding_box().center();
  if (closed) {
    double volume = 0.0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (std::int32_t f = 0; f < part.num_faces(); ++f) {
      const Eigen::Vector3d a = part.vertex(part.faces()(f, 0)) - origin, b = part.vertex(part.faces()(f, 1)) - origin,
                            c = part.vertex(part.faces()(f, 2)) - origin;
      const double v = a.dot(b.cross(c)) / 6.0;
      volume += v;
      moment += v * (a + b + c) / 4.0;
    }
    const double scale = std::pow(part.diagonal(), 3);
    if (std::abs(volume) > 1e-12 * scale) return origin + moment / volume;
  }
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double area = 0.0;
  for (std::int32_t f = 0; f < part.num_faces(); ++f) {
    area += part.face_areas()[f];
    moment += part.face_areas()[f] * (part.centroid(f) - origin);
  }
  return area > 0.0 ? Eigen::Vector3d(origin + moment / area) : origin;
}

std::vector<RestingPose> resting_poses(const TriMesh& part, bool closed) {
  std::vector<RestingPose> out;
  std::vector<std::uint8_t> used(static_cast<std::size_t>(part.num_vertices()), 0);
  for (std::int32_t f = 0; f < part.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) used[static_cast<std::size_t>(part.faces()(f, k))] = 1;
  std::vector<Eigen::Vector3d> points;
  for (std::int32_t v = 0; v < part.num_vertices(); ++v)
    if (used[static_cast<std::size_t>(v)]) points.push_back(part.vertex(v));
  const auto triangles = detail::convex_hull_triangles(points);
  if (triangles.empty()) return out;
  const double diag = part.diagonal();
  // Hull triangles on one plane make one facet.
  struct Facet {
    Eigen::Vector3d normal;
    double offset = 0.0, area = 0.0;
    std::vector<Eigen::Vector3d> points;
  };
  std::vector<Facet> facets;
  for (const auto& t : triangles) {
    Eigen::Vector3d n = (t[1] - t[0]).cross(t[2] - t[0]);
    const double twice_area = n.norm();
    if (!(twice_area > 1e-14 * diag * diag)) continue;
    n /= twice_area;
    const double d = n.dot(t[0]);
    auto same = std::find_if(facets.begin(), facets.end(), [&](const Facet& g) {
      return g.normal.dot(n) > 1.0 - 1e-10 && std::abs(g.offset - d) < 1e-7 * diag;
    });
    if (same == facets.end()) {
      facets.push_back({n, d, 0.0, {}});
      same = facets.end() - 1;
    }
    same->area += 0.5 * twice_area;
    same->points.insert(same->points.end(), t.begin(), t.end());
  }
  const Eigen::Vector3d com = centre_of_mass(part, closed);
  for (const Facet& g : facets) {
    const double height = g.offset - g.normal.dot(com);
    if (!(height > 1e-9 * diag)) continue;
    const Eigen::Matrix3d frame = frame_with_z(g.normal);
    std::vector<Eigen::Vector2d> flat;
    for (const Eigen::Vector3d& p : g.points) flat.emplace_back(frame.col(0).dot(p), frame.col(1).dot(p));
    const std::vector<Eigen::Vector2d> polygon = convex_polygon(flat);
    if (polygon.size() < 3) continue;
    const Eigen::Vector2d foot(frame.col(0).dot(com), frame.col(1).dot(com));
    double margin = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < polygon.size(); ++k) {
      const Eigen::Vector2d a = polygon[k], edge = polygon[(k + 1) % polygon.size()] - a;
      const double along = edge.norm();
      if (along <= 0.0) continue;
      margin = std::min(margin, (edge.x() * (foot - a).y() - edge.y() * (foot - a).x()) / along);
    }
    if (!(margin > 1e-9 * diag)) continue;  // the centre of mass is not above the facet: it tips over
    RestingPose pose;
    pose.down_normal = g.normal;
    pose.rotation = Eigen::Quaterniond::FromTwoVectors(g.normal, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.tipping_angle_rad = std::atan2(margin, height);
    pose.support_area_m2 = g.area;
    out.push_back(pose);
  }
  std::stable_sort(out.begin(), out.end(), [](const RestingPose& a, const RestingPose& b) {
    if (a.tipping_angle_rad != b.tipping_angle_rad) return a.tipping_angle_rad > b.tipping_angle_rad;
    if (a.support_area_m2 != b.support_area_m2) return a.support_area_m2 > b.support_area_m2;
    return std::lexicographical_compare(a.down_normal.data(), a.down_normal.data() + 3, b.down_normal.data(),
                                        b.down_normal.data() + 3);
  });
  return out;
}

Eigen::Vector3d rpy_of(const Eigen::Matrix3d& rotation) {
  const Eigen::Vector3d ypr = rotation.eulerAngles(2, 1, 0);
  return {ypr[2], ypr[1], ypr[0]};
}

std::vector<Setup> setup_candidates(const TriMesh& part, bool closed, const Cell& cell) {
  std::vector<Setup> out;
  Setup own;
  own.rpy_rad = cell.part_rpy_rad;
  own.label = "as the cell places it";
  out.push_back(own);
  const std::vector<RestingPose> poses = resting_poses(part, closed);
  const std::size_t count = std::min(poses.size(), static_cast<std::size_t>(std::max(0, cell.setup_search.resting_poses)));
  const int turns = std::max(1, cell.setup_search.turns);
  for (std::size_t i = 0; i < count; ++i) {
    for (int t = 0; t < turns; ++t) {
      const double turn = 2.0 * M_PI * t / turns;
      Setup s;
      s.rpy_rad = rpy_of(Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()).toRotationMatrix() * poses[i].rotation);
      s.tipping_angle_rad = poses[i].tipping_angle_rad;
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, ", turned %.0f deg about the vertical", degrees(turn));
      s.label = "resting pose " + std::to_string(i + 1) + " (the side with outward normal " +
                vec_text(poses[i].down_normal) + " in the part's file down" + buffer + ")";
      out.push_back(s);
    }
  }
  return out;
}

std::vector<std::int32_t> choose_setups(const std::vector<std::vector<double>>& angle, int max_setups) {
  const std::size_t n = angle.size();
  if (n == 0) return {};
  const std::size_t m = angle.front().size();
  std::vector<std::uint8_t> wanted(m, 0);
  std::size_t universe = 0;
  for (std::size_t v = 0; v < m; ++v) {
    for (std::size_t c = 0; c < n && !wanted[v]; ++c) wanted[v] = angle[c][v] >= 0.0;
    universe += wanted[v];
  }
  if (universe == 0) return {0};
  struct Score {
    std::size_t covered = 0;
    double correction = 0.0;
    bool better_than(const Score& o) const {
      return covered != o.covered ? covered > o.covered : correction < o.correction - 1e-12;
    }
  };
  auto score = [&](const std::vector<std::int32_t>& chosen) {
    Score s;
    for (std::size_t v = 0; v < m; ++v) {
      double best = -1.0;
      for (const std::int32_t c : chosen) {
        const double a = angle[static_cast<std::size_t>(c)][v];
        if (a >= 0.0 && (best < 0.0 || a < best)) best = a;
      }
      if (best >= 0.0) {
        ++s.covered;
        s.correction += best;
      }
    }
    return s;
  };
  std::vector<std::int32_t> best_set;
  Score best_score;
  const int most = std::max(1, std::min<int>(max_setups, static_cast<int>(n)));
  for (int k = 1; k <= most; ++k) {
    double combinations = 1.0;
    for (int i = 0; i < k; ++i) combinations *= static_cast<double>(n - static_cast<std::size_t>(i)) / (i + 1);
    std::vector<std::int32_t> round_best;
    Score round_score;
    auto consider = [&](const std::vector<std::int32_t>& set) {  // the first of equals stays
      const Score s = score(set);
      if (round_best.empty() || s.better_than(round_score)) {
        round_best = set;
        round_score = s;
      }
    };
    // Every subset costs k x m to score: weighed exhaustively while that stays
    // below a second or so (every size up to 3 on 25 candidates and 10^4 viewpoints).
    if (combinations <= 2e5 && combinations * k * static_cast<double>(m) <= 1e9) {
      // Every k-subset, in lexicographic order: the earliest wins ties.
      std::vector<std::int32_t> pick(static_cast<std::size_t>(k));
      std::iota(pick.begin(), pick.end(), 0);
      while (true) {
        consider(pick);
        int i = k - 1;
        while (i >= 0 && pick[static_cast<std::size_t>(i)] == static_cast<std::int32_t>(n) - k + i) --i;
        if (i < 0) break;
        ++pick[static_cast<std::size_t>(i)];
        for (int j = i + 1; j < k; ++j) pick[static_cast<std::size_t>(j)] = pick[static_cast<std::size_t>(j - 1)] + 1;
      }
    } else {
      // Too many to weigh: the best of one size smaller and the candidate that adds the most.
      for (std::size_t c = 0; c < n; ++c) {
        if (std::find(best_set.begin(), best_set.end(), static_cast<std::int32_t>(c)) != best_set.end()) continue;
        std::vector<std::int32_t> trial = best_set;
        trial.push_back(static_cast<std::int32_t>(c));
        consider(trial);
      }
      std::sort(round_best.begin(), round_best.end());
    }
    if (best_set.empty() || round_score.better_than(best_score)) {
      best_set = round_best;
      best_score = round_score;
    }
    if (best_score.covered == universe) break;
  }
  return best_set;
}

std::string setup_instruction(std::size_t index, const Setup& setup, const Eigen::Isometry3d& pose,
                              const Eigen::Isometry3d* previous) {
  const Eigen::Matrix3d r = pose.linear();
  const Eigen::Vector3d down = r.transpose() * -Eigen::Vector3d::UnitZ();
  std::string out = "Setup " + std::to_string(index + 1) + ": ";
  char buffer[160];
  if (previous == nullptr) {
    const Eigen::AngleAxisd turn(r);
    if (std::abs(turn.angle()) < 1e-9) {
      out += "set the part on the holder as its file has it";
    } else {
      std::snprintf(buffer, sizeof buffer, "set the part on the holder turned by %.1f deg about the axis ",
                    degrees(turn.angle()));
      out += buffer + vec_text(turn.axis()) + " from its file's frame";
    }
  } else {
    const Eigen::AngleAxisd turn(r * previous->linear().transpose());
    if (std::abs(turn.angle()) < 1e-9) {
      out += "leave the part as it is";
    } else {
      std::snprintf(buffer, sizeof buffer, "take the part off the holder, turn it by %.1f deg about the axis ",
                    degrees(turn.angle()));
      out += buffer + vec_text(turn.axis()) + " of the robot base frame, and set it back on the holder";
    }
  }
  out += ", so that the side with outward normal " + vec_text(down) + " in the part's file faces down";
  if (setup.offset_m.norm() > 0.0) out += ", moved by " + vec_text(setup.offset_m, "%.4f") + " m from the cell's part position";
  return out + ".";
}

}  // namespace coverpath
