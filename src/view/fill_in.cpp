#include "coverpath/view/fill_in.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/geodesic/exact_geodesic.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <queue>
#include <shared_mutex>
#include <string>
#include <unordered_map>
#include <utility>

namespace coverpath {
namespace {

void check(const FillInOptions& o) {
  if (!(o.target_pct >= 0.0 && o.target_pct <= 100.0)) {
    throw OptionError("--coverage-target must lie in [0, 100] %, not " + std::to_string(o.target_pct));
  }
  if (!(o.radius_m > 0.0) || !(o.standoff_m > 0.0) || !(o.max_angle_rad > 0.0) || !(o.offset_m >= 0.0)) {
    throw OptionError("fill-in: the nozzle radius, standoff and angle must be positive");
  }
  if (!(o.spacing_rel >= 0.0) || o.rounds < 1) throw OptionError("fill-in: a non-negative spacing and one round or more");
}

// Face centroids in a hash grid of a fixed cell: is any within the cell's
// size of a point?
class CentroidGrid {
 public:
  CentroidGrid(const TriMesh& mesh, double cell) : mesh_(mesh), cell_(cell) {}
  void add(std::int32_t f) { cells_[key(mesh_.centroid(f))].push_back(f); }
  //! Any added centroid closer than `radius` (at most the cell) to p.
  bool any_within(const Eigen::Vector3d& p, double radius) const {
    const Key k = key(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find({k.x + dx, k.y + dy, k.z + dz});
          if (it == cells_.end()) continue;
          for (const std::int32_t g : it->second) {
            if ((mesh_.centroid(g) - p).squaredNorm() < radius * radius) return true;
          }
        }
    return false;
  }

 private:
  struct Key {
    std::int64_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      return static_cast<std::size_t>(k.x * 73856093) ^ static_cast<std::size_t>(k.y * 19349663) ^
             static_cast<std::size_t>(k.z * 83492791);
    }
  };
  Key key(const Eigen::Vector3d& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x() / cell_)), static_cast<std::int64_t>(std::floor(p.y() / cell_)),
            static_cast<std::int64_t>(std::floor(p.z() / cell_))};
  }
  const TriMesh& mesh_;
  double cell_;
  std::unordered_map<Key, std::vector<std::int32_t>, Hash> cells_;
};

// Faces at least `spacing` apart (centroids), first come first served in face order.
std::vector<std::int32_t> spread_faces(const TriMesh& mesh, std::span<const std::int32_t> faces, double spacing) {
  if (spacing <= 0.0) return {faces.begin(), faces.end()};
  CentroidGrid grid(mesh, spacing);
  std::vector<std::int32_t> out;
  for (const std::int32_t f : faces) {
    if (grid.any_within(mesh.centroid(f), spacing)) continue;
    grid.add(f);
    out.push_back(f);
  }
  return out;
}

// The faces that may carry an aim: within `reach` of an open face's centroid
// (an aim between two gaps can blow both), not barred, not zero-area.
std::vector<std::int32_t> aim_faces(const TriMesh& mesh, std::span<const std::uint8_t> open,
                                    std::span<const std::uint8_t> no_aim, double reach) {
  std::vector<std::int32_t> out;
  if (reach <= 0.0) {
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
      if (open[f] && !no_aim[f]) out.push_back(f);
    }
    return out;
  }
  CentroidGrid grid(mesh, reach);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    if (open[f]) grid.add(f);
  }
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    if (no_aim[f] || mesh.face_areas()(f) <= 0.0) continue;
    if (open[f] || grid.any_within(mesh.centroid(f), reach)) out.push_back(f);
  }
  return out;
}

// The footprint's radius at a standoff: r_c at r_s, shrinking with the jet's
// cone closer in.
double footprint_at(const FillInOptions& o, double standoff) {
  return standoff < o.standoff_m ? Nozzle{.radius_m = o.radius_m, .standoff_m = o.standoff_m}.radius_at(standoff)
                                 : o.radius_m;
}

// The faces of `disc` a shot with its tip at `tip` and its jet along -ray
// blows: within θ0 of the reversed jet, with a clear line to the tip (the
// disc already holds only faces within the footprint), ascending.
// With `only`, just the faces it accepts are considered (the rest are not
// cast for, and not in the result).
std::vector<std::int32_t> blown_by(const TriMesh& mesh, const RayCaster& caster, const GeodesicDisc& disc,
                                   const Eigen::Vector3d& tip, const Eigen::Vector3d& ray, const FillInOptions& o,
                                   const std::function<bool(std::int32_t)>& only = {}) {
  const double cos_max = std::cos(o.max_angle_rad);
  std::vector<std::int32_t> out;
  for (const std::int32_t g : disc.faces) {
    if (only && !only(g)) continue;
    const Eigen::Vector3d ng = mesh.normal(g);
    if (ng.dot(ray) < cos_max) continue;
    const Eigen::Vector3d from = mesh.centroid(g) + o.offset_m * ng;
    const double length = (tip - from).norm();
    if (length > 0.0 && caster.occluded(from, (tip - from) / length, 0.0, length)) continue;
    out.push_back(g);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Areas, face counts, mass centroids and neighbours of every cluster, from
// the face labels.
void refresh_clusters(const TriMesh& mesh, Segmentation& seg) {
  for (Cluster& c : seg.clusters) {
    c.area_m2 = 0.0;
    c.num_faces = 0;
    c.mass_centroid.setZero();
  }
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    Cluster& c = seg.clusters[seg.face_cluster[f]];
    c.area_m2 += mesh.face_areas()(f);
    c.mass_centroid += mesh.face_areas()(f) * mesh.centroid(f);
    ++c.num_faces;
  }
  for (Cluster& c : seg.clusters) {
    if (c.area_m2 > 0.0) c.mass_centroid /= c.area_m2;
  }
  set_cluster_neighbors(mesh, seg.face_cluster, seg.clusters);
}

struct Candidate {
  std::int32_t face = -1;
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();
  double standoff_m = 0.0;
  ViewStatus status = ViewStatus::kClear;
  std::vector<std::int32_t> faces;  // blown, ascending
  std::shared_ptr<const GeodesicDisc> disc;  // of its aim point
};

// The shots a candidate aim face offers: along its normal, along the mean
// normal of the still-open faces of its geodesic disc, and along `jet` (one
// known to reach the face), each when it differs from those before it. All
// at r_s, but `jet` at its own standoff where r_s is blocked for it, with
// the footprint shrunk to match.
std::vector<Candidate> candidates_at(const TriMesh& mesh, const RayCaster& caster, const CandidateRays& rays,
                                     std::int32_t face, std::span<const std::uint8_t> open, const ClearJet& jet,
                                     const FillInOptions& o) {
  const double cos_max = std::cos(o.max_angle_rad);
  const SurfacePoint aim{face, Eigen::Vector3d::Constant(1.0 / 3.0)};
  const Eigen::Vector3d p = mesh.centroid(face), n = mesh.normal(face);
  // Shared by the aim's candidates; the pipeline measures the picked ones on it.
  const auto disc_ptr = std::make_shared<const GeodesicDisc>(geodesic_disc(mesh, aim, o.radius_m));
  struct Jet {
    Eigen::Vector3d direction;
    double standoff;
  };
  std::vector<Jet> jets{{n, o.standoff_m}};
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const std::int32_t g : disc_ptr->faces) {
    if (open[g] && mesh.normal(g).dot(n) >= cos_max) mean += mesh.face_areas()(g) * mesh.normal(g);
  }
  const double cos_same = std::cos(5.0 * M_PI / 180.0);
  auto add = [&](const Eigen::Vector3d& d, double standoff) {
    if (d.norm() == 0.0) return;
    const Eigen::Vector3d u = d.normalized();
    for (const Jet& e : jets)
      if (u.dot(e.direction) >= cos_same && standoff == e.standoff) return;
    jets.push_back({u, standoff});
  };
  add(mean, o.standoff_m);
  const bool near = jet.standoff_m > 0.0 && jet.standoff_m < o.standoff_m;
  add(jet.direction, near ? jet.standoff_m : o.standoff_m);
  std::vector<Candidate> out;
  for (const Jet& j : jets) {
    const ViewRay r = check_view(caster, rays, p, n, j.direction, j.standoff, o.offset_m);
    if (r.status == ViewStatus::kOccluded) continue;
    Candidate c;
    c.face = face;
    c.standoff_m = j.standoff;
    c.disc = disc_ptr;
    if (j.standoff < o.standoff_m) {  // the smaller footprint: the disc's inner part
      const double radius = footprint_at(o, j.standoff);
      GeodesicDisc inner;
      for (std::size_t k = 0; k < disc_ptr->faces.size(); ++k) {
        if (disc_ptr->distances[k] <= radius) {
          inner.faces.push_back(disc_ptr->faces[k]);
          inner.distances.push_back(disc_ptr->distances[k]);
        }
      }
      c.disc = std::make_shared<const GeodesicDisc>(std::move(inner));
    }
    c.ray = r.ray;
    c.status = r.status == ViewStatus::kClear ? ViewStatus::kClear : ViewStatus::kCorrected;
    c.faces = blown_by(mesh, caster, *c.disc, p + j.standoff * r.ray, r.ray, o);
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace

FillInResult choose_fill_in(const TriMesh& mesh, const RayCaster& caster, const CandidateRays& rays,
                            std::span<const std::uint8_t> blown_in, std::span<const std::uint8_t> unblowable,
                            std::span<const std::uint8_t> no_aim_in, const FillInOptions& options,
                            std::span<const ClearJet> clear_jets) {
  const auto start = std::chrono::steady_clock::now();
  check(options);
  const std::int32_t nf = mesh.num_faces();
  const auto size = static_cast<std::size_t>(nf);
  if (blown_in.size() != size || (!unblowable.empty() && unblowable.size() != size) ||
      (!no_aim_in.empty() && no_aim_in.size() != size)) {
    throw Error(ErrorKind::kInternal, "fill-in: per-face inputs of the wrong size");
  }
  const Eigen::VectorXd& area = mesh.face_areas();
  const double total = mesh.total_area();
  // open: still to blow (not blown, not unblowable, not zero-area).
  std::vector<std::uint8_t> open(size, 0), no_aim(size, 0);
  double done = 0.0;
  for (std::size_t f = 0; f < size; ++f) {
    const bool lost = !unblowable.empty() && unblowable[f];
    if (blown_in[f] || lost) {
      done += area(f);
    } else if (area(f) > 0.0) {
      open[f] = 1;
    }
    no_aim[f] = !no_aim_in.empty() && no_aim_in[f];
  }
  const std::vector<std::uint8_t> opened = open;  // what the fill-in set out to blow
  FillInResult out;
  auto share = [&] { return total > 0.0 ? 100.0 * done / total : 100.0; };
  out.before_pct = share();
  const double goal = options.target_pct / 100.0 * total;
  for (std::int32_t round = 0; round < options.rounds && done < goal; ++round) {
    ++out.rounds;
    const std::vector<std::int32_t> open_faces = aim_faces(mesh, open, no_aim, options.aim_reach_rel * options.radius_m);
    // Denser each round; on a dense mesh never more aims than the cap (each
    // costs an exact geodesic disc), so the spacing grows back until they fit.
    // On a part smaller than the nozzle the spacing follows the part instead.
    const double scale = std::min(options.radius_m, mesh.diagonal() / 8.0);
    // The last round aims at every open face: a face whose clear jet only
    // its own centroid has (a large face of a CAD part, a narrow opening)
    // is blown by no neighbour's shot.
    double spacing = round + 1 == options.rounds ? 0.0 : options.spacing_rel * scale / std::pow(2.0, round);
    std::vector<std::int32_t> aims = spread_faces(mesh, open_faces, spacing);
    if (spacing == 0.0 && static_cast<std::int64_t>(aims.size()) > options.max_aims_per_round) {
      spacing = options.spacing_rel * scale / std::pow(2.0, round);
    }
    while (static_cast<std::int64_t>(aims.size()) > options.max_aims_per_round && spacing > 0.0) {
      spacing *= 1.5;
      aims = spread_faces(mesh, open_faces, spacing);
    }
    std::vector<std::vector<Candidate>> per_aim(aims.size());
    tbb::parallel_for(std::size_t{0}, aims.size(),
                      [&](std::size_t i) {
                        const ClearJet jet = clear_jets.empty() ? ClearJet{}
                                                                : clear_jets[static_cast<std::size_t>(aims[i])];
                        per_aim[i] = candidates_at(mesh, caster, rays, aims[i], open, jet, options);
                      });
    std::vector<Candidate> candidates;
    for (auto& list : per_aim) {
      for (auto& c : list) candidates.push_back(std::move(c));
    }
    out.candidates += static_cast<std::int64_t>(candidates.size());
    // Lazy greedy by open area (gains only shrink); ties to the lower index.
    auto gain = [&](const Candidate& c) {
      double g = 0.0;
      for (const std::int32_t f : c.faces) g += open[f] ? area(f) : 0.0;
      return g;
    };
    using Entry = std::pair<double, std::int64_t>;
    std::priority_queue<Entry> queue;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const double g = gain(candidates[i]);
      if (g > 0.0) queue.emplace(g, -static_cast<std::int64_t>(i));
    }
    while (done < goal && !queue.empty()) {
      const auto [g, neg] = queue.top();
      queue.pop();
      Candidate& c = candidates[static_cast<std::size_t>(-neg)];
      if (no_aim[c.face]) continue;  // its face's other jet was picked
      const double now = gain(c);
      if (now <= 0.0) continue;
      if (now < g && !queue.empty() && now < queue.top().first) {
        queue.emplace(now, neg);
        continue;
      }
      FillInShot shot;
      shot.aim = {c.face, Eigen::Vector3d::Constant(1.0 / 3.0)};
      shot.aim_point = mesh.centroid(c.face);
      shot.ray = c.ray;
      shot.standoff_m = c.standoff_m < options.standoff_m ? c.standoff_m : 0.0;
      shot.status = c.status;
      shot.disc = c.disc;
      for (const std::int32_t f : c.faces) {
        if (open[f]) {
          open[f] = 0;
          done += area(f);
        }
      }
      no_aim[c.face] = 1;
      shot.faces = std::move(c.faces);
      out.shots.push_back(std::move(shot));
    }
  }
  // Greedy cannot take a pick back, and later shots can make an earlier one
  // redundant: drop, earliest first, every shot whose faces no other shot
  // blows add up to less than the slack above the target.
  std::vector<std::int32_t> shots_on(size, 0);
  for (const FillInShot& shot : out.shots) {
    for (const std::int32_t f : shot.faces) ++shots_on[f];
  }
  std::vector<std::uint8_t> dropped(out.shots.size(), 0);
  for (std::size_t k = 0; k < out.shots.size(); ++k) {
    double unique = 0.0;
    for (const std::int32_t f : out.shots[k].faces) {
      if (shots_on[f] == 1 && opened[f]) unique += area(f);
    }
    if (done - unique < goal) continue;
    dropped[k] = 1;
    done -= unique;
    for (const std::int32_t f : out.shots[k].faces) --shots_on[f];
    ++out.pruned;
  }
  // The kept shots, and the faces each is the first of them to blow.
  std::vector<FillInShot> kept;
  std::vector<std::uint8_t> blown(blown_in.begin(), blown_in.end());
  for (std::size_t k = 0; k < out.shots.size(); ++k) {
    if (dropped[k]) continue;
    FillInShot& shot = out.shots[k];
    for (const std::int32_t f : shot.faces) {
      if (!blown[f]) shot.new_faces.push_back(f);
      blown[f] = 1;
    }
    kept.push_back(std::move(shot));
  }
  out.shots = std::move(kept);
  out.after_pct = share();
  out.reached = done >= goal;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

Segmentation with_fill_in(const TriMesh& mesh, Segmentation seg, const FillInResult& fill_in) {
  if (fill_in.shots.empty()) return seg;
  const auto m0 = static_cast<std::int32_t>(seg.clusters.size());
  std::vector<std::uint8_t> generator_face(static_cast<std::size_t>(mesh.num_faces()), 0);
  for (const Cluster& c : seg.clusters) generator_face[c.generator_face] = 1;
  for (std::size_t k = 0; k < fill_in.shots.size(); ++k) {
    const FillInShot& shot = fill_in.shots[k];
    Cluster c;
    c.id = m0 + static_cast<std::int32_t>(k);
    c.generator_face = shot.aim.face;
    c.generator_barycentric = shot.aim.barycentric;
    c.generator = shot.aim_point;
    c.normal = shot.ray;
    c.part = seg.clusters[seg.face_cluster[shot.aim.face]].part;
    c.fill_in = true;
    c.standoff_m = shot.standoff_m;
    if (generator_face[shot.aim.face]) {
      throw Error(ErrorKind::kInternal, "fill-in shot " + std::to_string(k) + " aims at another cluster's generator face");
    }
    // A cluster's generator face stays its own, so its patch holds its aim.
    for (const std::int32_t f : shot.new_faces) {
      if (!generator_face[f]) seg.face_cluster[f] = c.id;
    }
    seg.face_cluster[shot.aim.face] = c.id;
    generator_face[shot.aim.face] = 1;
    seg.clusters.push_back(std::move(c));
  }
  refresh_clusters(mesh, seg);
  return seg;
}

std::vector<std::int32_t> redundant_viewpoints(const TriMesh& mesh, std::span<const std::vector<std::int32_t>> blown,
                                               std::span<const std::uint8_t> unblowable, double target_pct,
                                               std::span<const std::uint8_t> keep) {
  const auto nf = static_cast<std::size_t>(mesh.num_faces());
  const Eigen::VectorXd& area = mesh.face_areas();
  std::vector<std::int32_t> count(nf, 0);
  for (const auto& faces : blown)
    for (const std::int32_t f : faces) ++count[static_cast<std::size_t>(f)];
  double done = 0.0;
  for (std::size_t f = 0; f < nf; ++f)
    if (count[f] > 0 || (!unblowable.empty() && unblowable[f])) done += area(static_cast<Eigen::Index>(f));
  const double goal = target_pct / 100.0 * mesh.total_area();
  // The area only viewpoint v blows (faces another shot or the unblowable set covers do not count).
  auto alone = [&](std::size_t v) {
    double a = 0.0;
    for (const std::int32_t f : blown[v]) {
      const auto g = static_cast<std::size_t>(f);
      if (count[g] == 1 && !(!unblowable.empty() && unblowable[g])) a += area(f);
    }
    return a;
  };
  // Lazy by the area alone (it only grows as others leave), the smallest
  // first, ties to the higher id.
  using Entry = std::pair<double, std::int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  for (std::size_t v = 0; v < blown.size(); ++v) {
    if (keep.empty() || !keep[v]) queue.emplace(alone(v), -static_cast<std::int32_t>(v));
  }
  std::vector<std::int32_t> out;
  while (!queue.empty()) {
    const auto [a, neg] = queue.top();
    queue.pop();
    const auto v = static_cast<std::size_t>(-neg);
    const double now = alone(v);
    if (now > a && !queue.empty() && now > queue.top().first) {
      queue.emplace(now, neg);
      continue;
    }
    if (now > 0.0 && done - now < goal) break;  // the cheapest no longer fits, so none does
    done -= now;
    for (const std::int32_t f : blown[v]) --count[static_cast<std::size_t>(f)];
    out.push_back(static_cast<std::int32_t>(v));
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::int32_t drop_clusters(const TriMesh& mesh, Segmentation& seg, std::span<const std::int32_t> drop,
                           std::vector<std::int32_t>& new_id) {
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  // 0: kept, 1: to drop, 2: dropped (its faces joined another).
  std::vector<std::uint8_t> dropped(static_cast<std::size_t>(m), 0);
  for (const std::int32_t c : drop) dropped[static_cast<std::size_t>(c)] = 1;
  // Rounds: a dropped cluster next to a kept one of its part goes into the
  // one it shares the longest border with; one surrounded by dropped ones
  // waits for them.
  for (bool moved = true; moved;) {
    moved = false;
    std::vector<std::unordered_map<std::int32_t, double>> border(static_cast<std::size_t>(m));
    for (std::int32_t e = 0; e < mesh.num_edges(); ++e) {
      const auto faces = mesh.edge_faces().row(e);
      const double length = (mesh.vertex(mesh.edge_vertices()(e, 0)) - mesh.vertex(mesh.edge_vertices()(e, 1))).norm();
      for (const std::int32_t f : faces)
        for (const std::int32_t g : faces) {
          const std::int32_t a = seg.face_cluster[f], b = seg.face_cluster[g];
          if (a == b || dropped[static_cast<std::size_t>(a)] != 1 || dropped[static_cast<std::size_t>(b)] != 0) continue;
          if (seg.clusters[static_cast<std::size_t>(a)].part != seg.clusters[static_cast<std::size_t>(b)].part) continue;
          border[static_cast<std::size_t>(a)][b] += length;
        }
    }
    std::vector<std::int32_t> into(static_cast<std::size_t>(m), -1);
    for (std::int32_t c = 0; c < m; ++c) {
      double best = -1.0;
      for (const auto& [other, length] : border[static_cast<std::size_t>(c)]) {
        if (length > best || (length == best && other < into[static_cast<std::size_t>(c)])) {
          best = length;
          into[static_cast<std::size_t>(c)] = other;
        }
      }
    }
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
      const std::int32_t to = into[static_cast<std::size_t>(seg.face_cluster[f])];
      if (to >= 0) seg.face_cluster[f] = to;
    }
    for (std::int32_t c = 0; c < m; ++c) {
      if (into[static_cast<std::size_t>(c)] < 0) continue;
      dropped[static_cast<std::size_t>(c)] = 2;  // gone: its faces are another's now
      moved = true;
    }
  }
  // Renumber what is left; a dropped cluster that found no home stays.
  new_id.assign(static_cast<std::size_t>(m), -1);
  std::vector<Cluster> kept;
  for (std::int32_t c = 0; c < m; ++c) {
    if (dropped[static_cast<std::size_t>(c)] == 2) continue;
    new_id[static_cast<std::size_t>(c)] = static_cast<std::int32_t>(kept.size());
    kept.push_back(std::move(seg.clusters[static_cast<std::size_t>(c)]));
    kept.back().id = new_id[static_cast<std::size_t>(c)];
  }
  const auto removed = static_cast<std::int32_t>(m - static_cast<std::int32_t>(kept.size()));
  for (std::int32_t& c : seg.face_cluster) c = new_id[static_cast<std::size_t>(c)];
  seg.clusters = std::move(kept);
  refresh_clusters(mesh, seg);
  return removed;
}

namespace {

// The state of move_aims_into_gaps: what each cluster's shot blows, how many
// shots blow each face, and the moves that change them.
class GapMover {
 public:
  struct Move {
    double gain = 0.0;
    std::size_t cluster = 0;
    std::int32_t face = -1;
    GeodesicDisc disc;
    std::vector<std::int32_t> faces;  // blown, ascending
    Eigen::Vector3d ray = Eigen::Vector3d::Zero();  // the new jet's (the cluster's normal); zero: kept
    bool partial = false;  // `faces` holds only those that price it (complete() adds the rest)
  };

  GapMover(const TriMesh& mesh, const RayCaster& caster, Segmentation& seg, std::span<const Viewpoint> viewpoints,
           GeodesicDiscs& discs, std::span<const std::uint8_t> unblowable, const FillInOptions& o,
           bool move_fill_in = false)
      : mesh_(mesh), caster_(caster), seg_(seg), discs_(discs), unblowable_(unblowable), o_(o),
        area_(mesh.face_areas()), cos_max_(std::cos(o.max_angle_rad)) {
    const std::size_t m = seg.clusters.size(), nf = static_cast<std::size_t>(mesh.num_faces());
    blown_.resize(m);
    tbb::parallel_for(std::size_t{0}, m, [&](std::size_t i) {
      const Viewpoint& v = viewpoints[i];
      if (v.status == ViewStatus::kOccluded) return;
      blown_[i] = blown_by(mesh, caster, GeodesicDisc{discs.faces[i], discs.distances[i]}, v.position, -v.direction, o);
    });
    counts_.assign(nf, 0);
    for (const auto& list : blown_)
      for (const std::int32_t f : list) ++counts_[f];
    generator_face_.assign(nf, 0);
    for (const Cluster& c : seg.clusters) generator_face_[c.generator_face] = 1;
    // A cluster moves only along its own normal's clear ray.
    movable_.assign(m, 0);
    for (std::size_t i = 0; i < m; ++i) {
      const Cluster& c = seg.clusters[i];
      movable_[i] = (move_fill_in || !c.fill_in) && c.standoff_m == 0.0 && viewpoints[i].status == ViewStatus::kClear &&
                    (-viewpoints[i].direction - c.normal.normalized()).norm() < 1e-9;
    }
  }

  //! Blown, unblowable or without area, as a share of the area (%).
  double done_pct() const {
    double done = 0.0;
    for (std::size_t f = 0; f < counts_.size(); ++f) done += open(f) ? 0.0 : area_(f);
    return mesh_.total_area() > 0.0 ? 100.0 * done / mesh_.total_area() : 100.0;
  }

  //! The gaps: edge-connected patches of open faces.
  std::vector<std::vector<std::int32_t>> gaps() const {
    std::vector<std::uint8_t> seen(counts_.size(), 0);
    std::vector<std::vector<std::int32_t>> out;
    for (std::size_t f = 0; f < counts_.size(); ++f) {
      if (seen[f] || !open(f)) continue;
      out.emplace_back();
      std::vector<std::int32_t> stack{static_cast<std::int32_t>(f)};
      seen[f] = 1;
      while (!stack.empty()) {
        const std::int32_t g = stack.back();
        stack.pop_back();
        out.back().push_back(g);
        for (int k = 0; k < 3; ++k) {
          const std::int32_t h = mesh_.face_neighbors()(g, k);
          if (h < 0 || seen[h] || !open(h)) continue;
          seen[h] = 1;
          stack.push_back(h);
        }
      }
    }
    return out;
  }

  //! The best move of one of the gap's nearest aims, against the current
  //! state; face -1 when none gains. Thread-safe (reads only).
  Move best_move(const std::vector<std::int32_t>& gap) const {
    Move best;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double a = 0.0;
    for (const std::int32_t f : gap) {
      centre += area_(f) * mesh_.centroid(f);
      a += area_(f);
    }
    centre /= a;
    // A gap larger than a footprint is no sliver between shots: the fill-in's.
    if (a > M_PI * o_.radius_m * o_.radius_m) return best;
    std::vector<Try> tries;
    for (const std::size_t i : nearest_aims(centre)) price_tries(i, centre, gap, tries);
    std::stable_sort(tries.begin(), tries.end(), [](const Try& x, const Try& y) { return x.price > y.price; });
    constexpr std::size_t kExact = 2;
    for (std::size_t j = 0; j < std::min(kExact, tries.size()); ++j) {
      const Try& t = tries[j];
      const Eigen::Vector3d p = mesh_.centroid(t.face), ray = seg_.clusters[t.cluster].normal.normalized();
      const std::shared_ptr<const GeodesicDisc> disc = disc_at(t.face);
      std::vector<std::int32_t> faces =
          blown_by(mesh_, caster_, *disc, p + o_.standoff_m * ray, ray, o_, counted());
      const double g = gain(t.cluster, faces);
      if (g > best.gain) best = {g, t.cluster, t.face, *disc, std::move(faces)};
    }
    best.partial = true;
    return best;
  }

  //! Makes the move when it still gains (after the moves made since it was
  //! priced) and neither its cluster nor its face is taken.
  //! What a move replaced, for undo.
  struct Undo {
    std::size_t cluster = 0;
    std::int32_t face = -1, new_face = -1, new_face_label = -1;
    Eigen::Vector3d barycentric, generator, normal;
    std::vector<std::int32_t> disc_faces;
    std::vector<float> disc_distances;
    std::vector<std::int32_t> blown;
  };

  bool apply(Move& mv, std::vector<std::uint8_t>& moved, std::vector<Undo>* log = nullptr) {
    if (mv.partial) throw Error(ErrorKind::kInternal, "GapMover::apply: a move not completed");
    if (moved[mv.cluster] || generator_face_[mv.face] || !(gain(mv.cluster, mv.faces) > 1e-9 * mesh_.total_area())) {
      return false;
    }
    Cluster& c = seg_.clusters[mv.cluster];
    if (log != nullptr) {
      log->push_back({mv.cluster, c.generator_face, mv.face, seg_.face_cluster[mv.face], c.generator_barycentric,
                      c.generator, c.normal, std::move(discs_.faces[mv.cluster]), std::move(discs_.distances[mv.cluster]),
                      blown_[mv.cluster]});
    }
    reblow(mv.cluster, std::move(mv.faces));
    generator_face_[c.generator_face] = 0;
    generator_face_[mv.face] = 1;
    c.generator_face = mv.face;
    c.generator_barycentric = Eigen::Vector3d::Constant(1.0 / 3.0);
    c.generator = mesh_.centroid(mv.face);
    if (mv.ray.squaredNorm() > 0.0) c.normal = mv.ray;
    seg_.face_cluster[mv.face] = c.id;  // its generator face stays its own
    discs_.faces[mv.cluster] = std::move(mv.disc.faces);
    discs_.distances[mv.cluster] = std::move(mv.disc.distances);
    moved[mv.cluster] = 1;
    return true;
  }

  //! Takes back a move apply logged (the last one first).
  void undo(Undo& u) {
    Cluster& c = seg_.clusters[u.cluster];
    reblow(u.cluster, std::move(u.blown));
    generator_face_[c.generator_face] = 0;
    generator_face_[u.face] = 1;
    seg_.face_cluster[u.new_face] = u.new_face_label;
    c.generator_face = u.face;
    c.generator_barycentric = u.barycentric;
    c.generator = u.generator;
    c.normal = u.normal;
    discs_.faces[u.cluster] = std::move(u.disc_faces);
    discs_.distances[u.cluster] = std::move(u.disc_distances);
  }

  bool movable(std::size_t i) const { return movable_[i] != 0; }

  //! Turns shot i to its generator face's clear jet, aimed at the face's
  //! centroid (closer than r_s when the jet is, its footprint shrunk to
  //! match), when its own face is open and that gains. Whether it did.
  bool turn_to(std::size_t i, const ClearJet& jet) {
    Cluster& c = seg_.clusters[i];
    const std::int32_t f = c.generator_face;
    if (!open(static_cast<std::size_t>(f)) || !(jet.standoff_m > 0.0)) return false;
    const double standoff = std::min(jet.standoff_m, o_.standoff_m);
    const double radius = footprint_at(o_, standoff);
    GeodesicDisc disc = geodesic_disc(mesh_, {f, Eigen::Vector3d::Constant(1.0 / 3.0)}, radius);
    const Eigen::Vector3d p = mesh_.centroid(f), ray = jet.direction.normalized();
    std::vector<std::int32_t> faces = blown_by(mesh_, caster_, disc, p + standoff * ray, ray, o_);
    if (!(gain(i, faces) > 1e-9 * mesh_.total_area())) return false;
    reblow(i, std::move(faces));
    c.generator_barycentric = Eigen::Vector3d::Constant(1.0 / 3.0);
    c.generator = p;
    c.normal = ray;
    c.standoff_m = standoff < o_.standoff_m ? standoff : 0.0;
    discs_.faces[i] = std::move(disc.faces);
    discs_.distances[i] = std::move(disc.distances);
    movable_[i] = 0;
    return true;
  }
  //! What a move search for shot i costs, in faces: those of its disc.
  std::int64_t search_cost(std::size_t i) const {
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(discs_.faces[i].size()));
  }

  //! The area only shot i blows (unblowable faces aside).
  double alone(std::size_t i) const {
    double a = 0.0;
    for (const std::int32_t f : blown_[i])
      if (counts_[f] == 1 && (unblowable_.empty() || !unblowable_[f])) a += area_(f);
    return a;
  }

  //! Leaves shot i out: what it blew is open unless another shot blows it.
  //! Returns what it blew, for restore.
  std::vector<std::int32_t> drop(std::size_t i) {
    for (const std::int32_t f : blown_[i]) --counts_[f];
    std::vector<std::int32_t> was = std::move(blown_[i]);
    blown_[i].clear();
    return was;
  }
  //! Puts a dropped shot back, blowing `faces` (what drop returned).
  void restore(std::size_t i, std::vector<std::int32_t> faces) {
    for (const std::int32_t f : faces) ++counts_[f];
    blown_[i] = std::move(faces);
  }
  //! The open area `faces` would blow.
  double open_area(const std::vector<std::int32_t>& faces) const {
    double a = 0.0;
    for (const std::int32_t f : faces) a += open(f) ? area_(f) : 0.0;
    return a;
  }
  const Eigen::Vector3d& aim(std::size_t i) const { return seg_.clusters[i].generator; }
  const std::vector<std::int32_t>& blown(std::size_t i) const { return blown_[i]; }
  //! Face f is blown, unblowable or without area.
  bool done(std::size_t f) const { return !open(f); }

  //! How far from shot i's aim a face can be and still count for one of
  //! best_local_move's tries: a try aims within (1/3 + 0.1) r_c, and its
  //! disc holds faces whose centroids lie within r_c of the aim
  //! (geodesically, so in space too). With no open face this near, no try
  //! can gain and best_local_move finds no move.
  double local_reach() const { return (1.0 + kLocalReach + 0.1) * o_.radius_m * (1.0 + 1e-9); }
  //! The open faces, their centroids on a grid of cell `cell`.
  CentroidGrid open_grid(double cell) const {
    CentroidGrid grid(mesh_, cell);
    for (std::size_t f = 0; f < counts_.size(); ++f)
      if (open(f)) grid.add(static_cast<std::int32_t>(f));
    return grid;
  }

  //! Shot i's best move near where it aims now, against the current state:
  //! tries on its tangent plane, up to a third of r_c away, each priced on
  //! the Euclidean ball as price_tries does, the best two on their exact
  //! discs. Face -1 when none gains. Thread-safe (reads only).
  Move best_local_move(std::size_t i) const {
    Move best;
    if (!movable_[i]) return best;
    const Cluster& c = seg_.clusters[i];
    const Eigen::Vector3d ray = c.normal.normalized();
    Eigen::Vector3d u = ray.unitOrthogonal(), v = ray.cross(u);
    constexpr double kReach = kLocalReach;
    const std::vector<std::int32_t> around = faces_near(c.generator_face, c.generator, (1.0 + kReach) * o_.radius_m);
    constexpr std::array<double, 3> kSteps{0.1, 0.2, 1.0 / 3.0};
    constexpr int kAngles = 8;
    // What a ball is worth: the open area it blows, plus what only shot i
    // blows now that it keeps, less all that only shot i blows (gain()'s sum).
    double sole = 0.0;
    for (const std::int32_t f : blown_[i]) {
      if (counts_[f] == 1) sole += area_(f);
    }
    std::vector<std::int32_t> free_faces;
    const double aim_reach2 = std::pow((kReach + 0.1) * o_.radius_m, 2);
    // The neighbourhood, contiguous for the tries' loops: centroids,
    // area-weighted normals (for the mean), and for the faces a ball is
    // worth (open, or only shot i's) their normals and areas.
    const std::size_t na = around.size();
    std::vector<Eigen::Vector3d> near_centroid(na), near_normal(na), valued_normal(na);
    std::vector<double> valued_area(na, -1.0);  // -1: not valued
    for (std::size_t k = 0; k < na; ++k) {
      const std::int32_t f = around[k];
      near_centroid[k] = mesh_.centroid(f);
      near_normal[k] = area_(f) * mesh_.normal(f);
      if (area_(f) <= 0.0) continue;
      // Aim faces: near the tries' targets only.
      if (!generator_face_[f] && (near_centroid[k] - c.generator).squaredNorm() <= aim_reach2) free_faces.push_back(f);
      if (open(f) || (counts_[f] == 1 && std::binary_search(blown_[i].begin(), blown_[i].end(), f))) {
        valued_normal[k] = mesh_.normal(f);
        valued_area[k] = area_(f);
      }
    }
    const double r2 = o_.radius_m * o_.radius_m;
    std::vector<Try> tries;
    std::vector<std::size_t> ball;  // the neighbourhood's faces within r_c of a try's aim
    for (const double step : kSteps) {
      for (int k = 0; k < kAngles; ++k) {
        const double angle = 2.0 * M_PI * (k + (step == kSteps[1] ? 0.5 : 0.0)) / kAngles;
        const Eigen::Vector3d target = c.generator + step * o_.radius_m * (std::cos(angle) * u + std::sin(angle) * v);
        std::int32_t face = -1;
        double nearest = std::numeric_limits<double>::infinity();
        for (const std::int32_t f : free_faces) {
          const double e = (mesh_.centroid(f) - target).squaredNorm();
          if (e < nearest) {
            nearest = e;
            face = f;
          }
        }
        if (face < 0) continue;
        const Eigen::Vector3d p = mesh_.centroid(face);
        ball.clear();
        for (std::size_t q = 0; q < na; ++q) {
          if ((near_centroid[q] - p).squaredNorm() <= r2) ball.push_back(q);
        }
        // Two jets: the cluster's, and along the mean normal of the faces
        // the footprint would blow there.
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (const std::size_t q : ball) mean += near_normal[q];
        std::array<Eigen::Vector3d, 2> jets{ray, mean.norm() > 0.0 ? Eigen::Vector3d(mean.normalized()) : ray};
        const int num_jets = (jets[1] - jets[0]).norm() > 1e-3 ? 2 : 1;
        for (int j = 0; j < num_jets; ++j) {
          double price = -sole;
          for (const std::size_t q : ball) {
            if (valued_area[q] >= 0.0 && valued_normal[q].dot(jets[j]) >= cos_max_) price += valued_area[q];
          }
          if (price <= 0.0) continue;
          tries.push_back({price, i, face, jets[j]});
        }
      }
    }
    // The dearest first; a try's line of sight is cast only when it comes
    // up (most never do), and a try equal to the one before it is skipped.
    std::stable_sort(tries.begin(), tries.end(), [](const Try& x, const Try& y) { return x.price > y.price; });
    std::vector<Try> clear;
    constexpr std::size_t kExact = 2;
    for (const Try& t : tries) {
      if (clear.size() == kExact) break;
      if (!clear.empty() && clear.back().face == t.face && clear.back().ray == t.ray) continue;
      if (caster_.occluded(mesh_.centroid(t.face) + o_.offset_m * mesh_.normal(t.face), t.ray, 0.0, o_.standoff_m)) {
        continue;
      }
      clear.push_back(t);
    }
    for (const Try& t : clear) {
      const Eigen::Vector3d p = mesh_.centroid(t.face);
      const std::shared_ptr<const GeodesicDisc> disc = disc_at(t.face);
      std::vector<std::int32_t> faces =
          blown_by(mesh_, caster_, *disc, p + o_.standoff_m * t.ray, t.ray, o_, counted());
      const double g = gain(i, faces);
      if (g > best.gain) best = {g, i, t.face, *disc, std::move(faces), t.ray};
    }
    best.partial = true;
    return best;
  }

  //! All that a move best_move or best_local_move found blows, for apply.
  void complete(Move& mv) const {
    if (!mv.partial || mv.face < 0) return;
    const Eigen::Vector3d p = mesh_.centroid(mv.face);
    const Eigen::Vector3d ray =
        mv.ray.squaredNorm() > 0.0 ? mv.ray : Eigen::Vector3d(seg_.clusters[mv.cluster].normal.normalized());
    mv.faces = blown_by(mesh_, caster_, mv.disc, p + o_.standoff_m * ray, ray, o_);
    mv.partial = false;
  }

 private:
  static constexpr double kLocalReach = 1.0 / 3.0;  // best_local_move's tries, over r_c
  struct Try {
    double price;
    std::size_t cluster;
    std::int32_t face;
    Eigen::Vector3d ray = Eigen::Vector3d::Zero();  // zero: the cluster's normal
  };

  // What the moves are priced on: the faces that can change a shot's gain,
  // open ones and those one shot blows. gain() skips every other face, so
  // its sum over these is the same to the bit; complete() casts for the
  // rest of the winner's.
  std::function<bool(std::int32_t)> counted() const {
    return [this](std::int32_t g) { return counts_[g] == 1 || open(g); };
  }

  // Shot i blows `faces` instead of what it blew.
  void reblow(std::size_t i, std::vector<std::int32_t> faces) {
    for (const std::int32_t f : blown_[i]) --counts_[f];
    for (const std::int32_t f : faces) ++counts_[f];
    blown_[i] = std::move(faces);
  }

  // The exact geodesic disc of radius r_c around a face's centroid, computed
  // once (shots try the same faces again and again). Thread-safe.
  std::shared_ptr<const GeodesicDisc> disc_at(std::int32_t face) const {
    {
      std::shared_lock lock(disc_mutex_);
      if (const auto it = disc_cache_.find(face); it != disc_cache_.end()) return it->second;
    }
    auto disc = std::make_shared<const GeodesicDisc>(
        geodesic_disc(mesh_, {face, Eigen::Vector3d::Constant(1.0 / 3.0)}, o_.radius_m));
    std::unique_lock lock(disc_mutex_);
    return disc_cache_.emplace(face, std::move(disc)).first->second;
  }

  // The faces edge-connected to `face` through faces whose centroids lie
  // within `radius` of `centre` (a cheap stand-in for a geodesic disc),
  // ascending.
  std::vector<std::int32_t> faces_near(std::int32_t face, const Eigen::Vector3d& centre, double radius) const {
    thread_local std::vector<std::uint8_t> mark;  // all zero between calls
    mark.resize(area_.size(), 0);
    std::vector<std::int32_t> out{face}, stack{face};
    mark[face] = 1;
    const double r2 = radius * radius;
    while (!stack.empty()) {
      const std::int32_t g = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        for (const std::int32_t h : mesh_.edge_faces().row(mesh_.face_edges()(g, k))) {
          if (mark[h] || (mesh_.centroid(h) - centre).squaredNorm() > r2) continue;
          mark[h] = 1;
          out.push_back(h);
          stack.push_back(h);
        }
      }
    }
    for (const std::int32_t f : out) mark[f] = 0;
    std::sort(out.begin(), out.end());
    return out;
  }

  bool open(std::size_t f) const {
    return counts_[f] == 0 && area_(f) > 0.0 && (unblowable_.empty() || !unblowable_[f]);
  }

  // Open area a move gains, less the area only the moved shot blew.
  double gain(std::size_t i, const std::vector<std::int32_t>& after) const {
    double g = 0.0;
    std::size_t a = 0, b = 0;
    const std::vector<std::int32_t>& before = blown_[i];
    while (a < before.size() || b < after.size()) {
      if (b == after.size() || (a < before.size() && before[a] < after[b])) {
        if (counts_[before[a]] == 1) g -= area_(before[a]);  // only this shot blew it
        ++a;
      } else if (a == before.size() || after[b] < before[a]) {
        if (open(after[b])) g += area_(after[b]);
        ++b;
      } else {
        ++a;
        ++b;
      }
    }
    return g;
  }

  // The six movable aims nearest the point, within two footprint radii.
  std::vector<std::size_t> nearest_aims(const Eigen::Vector3d& centre) const {
    constexpr std::size_t kNearest = 6;
    std::vector<std::pair<double, std::size_t>> near;
    for (std::size_t i = 0; i < seg_.clusters.size(); ++i) {
      if (!movable_[i]) continue;
      const double d = (seg_.clusters[i].generator - centre).norm();
      if (d < 2.0 * o_.radius_m) near.emplace_back(d, i);
    }
    std::sort(near.begin(), near.end());
    if (near.size() > kNearest) near.resize(kNearest);
    std::vector<std::size_t> out;
    for (const auto& entry : near) out.push_back(entry.second);
    return out;
  }

  // Aim i tried at nine points a tenth to nine tenths of the way to the
  // centre (on the Bunny four points gave 507 viewpoints, nine 496, nineteen
  // 495), each priced on the Euclidean ball of radius r_c within θ0 of its
  // jet, without lines of sight: a superset of what it blows, so optimistic.
  void price_tries(std::size_t i, const Eigen::Vector3d& centre, const std::vector<std::int32_t>& gap,
                   std::vector<Try>& tries) const {
    constexpr std::array<double, 9> kSteps{0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
    const Cluster& c = seg_.clusters[i];
    const Eigen::Vector3d ray = c.normal.normalized();
    const std::array<const std::vector<std::int32_t>*, 2> around{&discs_.faces[i], &gap};
    for (const double t : kSteps) {
      // The aim face: the nearest centroid among the disc's and the gap's faces.
      const Eigen::Vector3d target = c.generator + t * (centre - c.generator);
      std::int32_t face = -1;
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto* list : around) {
        for (const std::int32_t f : *list) {
          const double e = (mesh_.centroid(f) - target).squaredNorm();
          if (!generator_face_[f] && area_(f) > 0.0 && e < nearest) {
            nearest = e;
            face = f;
          }
        }
      }
      if (face < 0) continue;
      const Eigen::Vector3d p = mesh_.centroid(face);
      if (caster_.occluded(p + o_.offset_m * mesh_.normal(face), ray, 0.0, o_.standoff_m)) continue;
      std::vector<std::int32_t> ball;
      for (const auto* list : around) {
        for (const std::int32_t f : *list) {
          if ((mesh_.centroid(f) - p).squaredNorm() <= o_.radius_m * o_.radius_m &&
              mesh_.normal(f).dot(ray) >= cos_max_) {
            ball.push_back(f);
          }
        }
      }
      std::sort(ball.begin(), ball.end());
      ball.erase(std::unique(ball.begin(), ball.end()), ball.end());
      if (const double price = gain(i, ball); price > 0.0) tries.push_back({price, i, face});
    }
  }

  const TriMesh& mesh_;
  const RayCaster& caster_;
  Segmentation& seg_;
  GeodesicDiscs& discs_;
  std::span<const std::uint8_t> unblowable_;
  const FillInOptions& o_;
  const Eigen::VectorXd& area_;
  double cos_max_;
  std::vector<std::vector<std::int32_t>> blown_;  // per cluster, ascending
  std::vector<std::int32_t> counts_;              // per face, shots blowing it
  std::vector<std::uint8_t> generator_face_, movable_;
  mutable std::shared_mutex disc_mutex_;
  mutable std::unordered_map<std::int32_t, std::shared_ptr<const GeodesicDisc>> disc_cache_;
};

}  // namespace

namespace {

// Applies the moves found (face -1: none), the biggest gain first, each
// re-priced against the moves made before it (a cluster moves once); calls
// made(k) for each move k applied and logs it when `log` is given. Returns
// how many were applied.
template <typename Made>
std::int32_t apply_by_gain(GapMover& mover, std::vector<GapMover::Move>& best, std::size_t clusters,
                           std::vector<GapMover::Undo>* log, Made made) {
  std::vector<std::size_t> by_gain;
  for (std::size_t k = 0; k < best.size(); ++k)
    if (best[k].face >= 0) by_gain.push_back(k);
  std::stable_sort(by_gain.begin(), by_gain.end(), [&](std::size_t x, std::size_t y) { return best[x].gain > best[y].gain; });
  std::vector<std::uint8_t> moved(clusters, 0);
  std::int32_t count = 0;
  for (const std::size_t k : by_gain) {
    if (!mover.apply(best[k], moved, log)) continue;
    ++count;
    made(k);
  }
  return count;
}

}  // namespace

AimMoves move_aims_into_gaps(const TriMesh& mesh, const RayCaster& caster, Segmentation& seg,
                             std::span<const Viewpoint> viewpoints, GeodesicDiscs& discs,
                             std::span<const std::uint8_t> unblowable, const FillInOptions& o, std::int32_t passes) {
  const auto start = std::chrono::steady_clock::now();
  check(o);
  const std::size_t m = seg.clusters.size();
  if (viewpoints.size() != m || discs.faces.size() != m) {
    throw Error(ErrorKind::kInternal, "move_aims_into_gaps: " + std::to_string(viewpoints.size()) + " viewpoints and " +
                                          std::to_string(discs.faces.size()) + " discs for " + std::to_string(m) +
                                          " clusters");
  }
  GapMover mover(mesh, caster, seg, viewpoints, discs, unblowable, o);
  AimMoves out;
  out.before_pct = mover.done_pct();
  if (out.before_pct < o.move_min_pct) passes = 0;
  for (std::int32_t pass = 0; pass < passes; ++pass) {
    const std::vector<std::vector<std::int32_t>> gaps = mover.gaps();
    if (pass == 0) out.gaps = static_cast<std::int32_t>(gaps.size());
    if (gaps.empty()) break;
    ++out.passes;
    // Per gap the best move against this pass's start, in parallel; then the
    // biggest gains first, each re-priced against the moves already made.
    std::vector<GapMover::Move> best(gaps.size());
    tbb::parallel_for(std::size_t{0}, gaps.size(), [&](std::size_t k) {
      best[k] = mover.best_move(gaps[k]);
      mover.complete(best[k]);
    });
    const std::int32_t made = apply_by_gain(mover, best, m, nullptr, [](std::size_t) {});
    out.moved += made;
    if (made == 0) break;
  }
  if (out.moved > 0) refresh_clusters(mesh, seg);
  out.after_pct = mover.done_pct();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

std::int32_t turn_to_clear_jets(const TriMesh& mesh, const RayCaster& caster, Segmentation& seg,
                                std::span<const Viewpoint> viewpoints, GeodesicDiscs& discs,
                                std::span<const std::uint8_t> unblowable, std::span<const ClearJet> clear_jets,
                                const FillInOptions& o) {
  check(o);
  const std::size_t m = seg.clusters.size();
  if (viewpoints.size() != m || discs.faces.size() != m ||
      clear_jets.size() != static_cast<std::size_t>(mesh.num_faces())) {
    throw Error(ErrorKind::kInternal, "turn_to_clear_jets: " + std::to_string(viewpoints.size()) + " viewpoints, " +
                                          std::to_string(discs.faces.size()) + " discs and " +
                                          std::to_string(clear_jets.size()) + " jets for " + std::to_string(m) +
                                          " clusters");
  }
  GapMover mover(mesh, caster, seg, viewpoints, discs, unblowable, o, true);
  std::int32_t turned = 0;
  for (std::size_t i = 0; i < m; ++i) {
    turned += mover.turn_to(i, clear_jets[static_cast<std::size_t>(seg.clusters[i].generator_face)]) ? 1 : 0;
  }
  return turned;
}

Tightening tighten_shots(const TriMesh& mesh, const RayCaster& caster, Segmentation& seg,
                         std::span<const Viewpoint> viewpoints, GeodesicDiscs& discs,
                         std::span<const std::uint8_t> unblowable, const FillInOptions& o, double target_pct,
                         std::int32_t rounds) {
  const auto start = std::chrono::steady_clock::now();
  check(o);
  const std::size_t m = seg.clusters.size();
  if (viewpoints.size() != m || discs.faces.size() != m) {
    throw Error(ErrorKind::kInternal, "tighten_shots: " + std::to_string(viewpoints.size()) + " viewpoints and " +
                                          std::to_string(discs.faces.size()) + " discs for " + std::to_string(m) +
                                          " clusters");
  }
  GapMover mover(mesh, caster, seg, viewpoints, discs, unblowable, o, true);
  Tightening out;
  out.before_pct = mover.done_pct();
  const double area = mesh.total_area();
  const double goal = target_pct / 100.0 * area;
  auto done = [&] { return mover.done_pct() / 100.0 * area; };
  std::vector<std::uint8_t> dropped(m, 0), tried(m, 0), dirty(m, 1);
  // A move or a drop changes what the shots within reach may gain.
  const double reach = 3.0 * o.radius_m;
  auto touch = [&](std::size_t j) {
    for (std::size_t i = 0; i < m; ++i)
      if (!dropped[i] && (mover.aim(i) - mover.aim(j)).norm() < reach) dirty[i] = 1;
  };
  // Leaves out the shots the others make redundant, the one that alone
  // blows least first (ties: the higher id), while the goal holds.
  auto drop_redundant = [&] {
    double now = done();
    while (true) {
      std::size_t victim = m;
      double least = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < m; ++i) {
        if (dropped[i]) continue;
        const double a = mover.alone(i);
        if (a < least || (a == least && victim < i)) {
          least = a;
          victim = i;
        }
      }
      if (victim == m || now - least < goal) break;
      mover.drop(victim);
      dropped[victim] = 1;
      now -= least;
      touch(victim);
    }
  };
  // Moves every dirty shot to its best place near where it is, biggest gains
  // first, each re-priced against the moves made; `log` can take them back.
  // The searches' cost so far, in faces of the searched shots' discs: a
  // sweep takes the dirty shots in order while the budget lasts (the rest
  // stay dirty), so where it stops does not depend on the machine.
  std::int64_t work = 0;
  auto sweep = [&](std::vector<GapMover::Undo>& log) {
    std::vector<std::size_t> which;
    for (std::size_t i = 0; i < m; ++i) {
      if (!dirty[i] || dropped[i] || !mover.movable(i) || work >= o.tighten_work) continue;
      which.push_back(i);
      work += mover.search_cost(i);
      dirty[i] = 0;
    }
    // A shot with no open face within reach has no move to find: skipped
    // (its search still counts against the budget, so where that stops
    // does not change).
    const double reach = mover.local_reach();
    const CentroidGrid open = mover.open_grid(reach);
    std::vector<GapMover::Move> best(which.size());
    tbb::parallel_for(std::size_t{0}, which.size(), [&](std::size_t k) {
      if (!open.any_within(mover.aim(which[k]), reach)) return;
      best[k] = mover.best_local_move(which[k]);
      mover.complete(best[k]);
    });
    return apply_by_gain(mover, best, m, &log, [&](std::size_t k) { touch(which[k]); });
  };
  drop_redundant();
  for (std::int32_t round = 0; round < rounds; ++round) {
    // Doomed for this round: the weakest shots not tried yet, out while the
    // others move into what they alone blew.
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < m; ++i)
      if (!dropped[i] && !tried[i]) order.push_back(i);
    std::vector<double> alone(m, 0.0);
    for (const std::size_t i : order) alone[i] = mover.alone(i);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return alone[x] < alone[y]; });
    const std::size_t active = static_cast<std::size_t>(std::count(dropped.begin(), dropped.end(), 0));
    order.resize(std::min(order.size(), std::max<std::size_t>(1, active / 50)));
    if (order.empty() || work >= o.tighten_work) break;
    ++out.rounds;
    out.tried += static_cast<std::int32_t>(order.size());
    std::vector<std::vector<std::int32_t>> saved(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      saved[k] = mover.drop(order[k]);
      dropped[order[k]] = 1;
      tried[order[k]] = 1;
      touch(order[k]);
    }
    std::vector<GapMover::Undo> log;
    std::int32_t made = 0;
    for (int pass = 0; pass < 3; ++pass) {
      const std::int32_t now = sweep(log);
      made += now;
      if (now == 0) break;
    }
    // Back in, the ones the goal needs: most open area first.
    double now = done();
    std::vector<std::uint8_t> back(order.size(), 0);
    while (now < goal) {
      std::size_t pick = order.size();
      double most = -1.0;
      for (std::size_t k = 0; k < order.size(); ++k) {
        if (back[k]) continue;
        const double a = mover.open_area(saved[k]);
        if (a > most) {
          most = a;
          pick = k;
        }
      }
      if (pick == order.size()) break;
      back[pick] = 1;
      mover.restore(order[pick], std::move(saved[pick]));
      dropped[order[pick]] = 0;
      now += most;
    }
    if (now < goal) {
      // The moves opened more than the doomed shots give back: the shots
      // move again, with every doomed one back, to win it back.
      for (std::size_t k = 0; k < order.size(); ++k) touch(order[k]);
      for (int pass = 0; pass < 3 && now < goal; ++pass) {
        const std::int32_t again = sweep(log);
        made += again;
        now = done();
        if (again == 0) break;
      }
    }
    if (now < goal) {
      // Still short: the round is undone.
      for (auto it = log.rbegin(); it != log.rend(); ++it) mover.undo(*it);
      made = 0;
    }
    out.moved += made;
    drop_redundant();
  }
  for (std::size_t i = 0; i < m; ++i)
    if (dropped[i]) out.dropped.push_back(static_cast<std::int32_t>(i));
  if (out.moved > 0) refresh_clusters(mesh, seg);
  out.after_pct = mover.done_pct();
  out.work = work;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace coverpath
