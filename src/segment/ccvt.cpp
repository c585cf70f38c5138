#include "coverpath/segment/ccvt.h"

#include "coverpath/core/exceptions.h"
#include "../core/detail/union_find.h"
#include "detail/point_index.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <random>

namespace coverpath {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Uniform double in [0, 1) from the raw 64-bit engine output: the std
// distributions are implementation-defined, this is the same everywhere.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// How many of the candidate list each generator keeps (its nearest others).
constexpr std::size_t kNeighbourListSize = 48;

void validate(const TriMesh& mesh, const CcvtOptions& o) {
  if (mesh.num_faces() == 0) throw OptionError("segment_ccvt: the mesh has no faces");
  if (o.num_clusters < 0) throw OptionError("--clusters must be positive, not " + std::to_string(o.num_clusters));
  if (o.num_clusters == 0 && !(o.nozzle_radius_m > 0.0)) {
    throw OptionError("--nozzle-radius must be positive when --clusters is not given");
  }
  if (o.num_clusters > mesh.num_faces()) {
    throw OptionError("--clusters " + std::to_string(o.num_clusters) + " exceeds the mesh's " +
                      std::to_string(mesh.num_faces()) + " faces; ask for at most one cluster per face");
  }
  if (!(o.clusters_per_disc >= 0.1 && o.clusters_per_disc <= 100.0)) {
    throw OptionError("the clusters per nozzle disc must lie in [0.1, 100], not " + std::to_string(o.clusters_per_disc));
  }
  if (!(o.feature_angle_rad >= 0.0 && o.feature_angle_rad < M_PI)) {
    throw OptionError("--feature-angle must lie in [0, 180) degrees (0: off)");
  }
  if (!(o.min_region_discs >= 0.0) || !std::isfinite(o.min_region_discs)) {
    throw OptionError("the smallest smooth region must be a non-negative number of nozzle discs");
  }
  if (!(o.alpha2 >= 0.0 && o.alpha2 <= 1.0)) throw OptionError("--alpha2 must lie in [0, 1]");
  if (!(o.alpha3 > -1.0 && o.alpha3 < 1.0)) throw OptionError("--alpha3 must lie in (-1, 1)");
  if (!(o.alpha4 > 1.0)) throw OptionError("--alpha4 must be greater than 1");
  if (o.alpha1_m < 0.0 || !std::isfinite(o.alpha1_m)) throw OptionError("--alpha1 must be positive (0 = diagonal / 6)");
  if (o.max_iterations < 1) throw OptionError("--max-iterations must be at least 1");
  if (!(o.tolerance >= 0.0)) throw OptionError("--tolerance must be non-negative");
}

// Splits m over the parts by area (largest remainder), at least one each and
// at most one per face.
std::vector<std::int32_t> clusters_per_part(const std::vector<double>& part_area,
                                            const std::vector<std::int32_t>& part_faces, std::int32_t m) {
  const auto np = static_cast<std::int32_t>(part_area.size());
  const double total = std::accumulate(part_area.begin(), part_area.end(), 0.0);
  std::vector<std::int32_t> count(np, 1);
  std::int32_t left = m - np;
  if (left <= 0) return count;
  std::vector<double> want(np);
  for (std::int32_t p = 0; p < np; ++p) want[p] = total > 0 ? m * part_area[p] / total : double(m) / np;
  // Give each part floor(want) - 1 more (it already has one), capped by its faces.
  for (std::int32_t p = 0; p < np && left > 0; ++p) {
    const auto extra = std::min<std::int32_t>({std::max<std::int32_t>(0, static_cast<std::int32_t>(want[p]) - 1),
                                               part_faces[p] - count[p], left});
    count[p] += extra;
    left -= extra;
  }
  // The rest by largest remainder (want - count), deterministic ties by index.
  while (left > 0) {
    std::int32_t best = -1;
    double best_gap = -std::numeric_limits<double>::infinity();
    for (std::int32_t p = 0; p < np; ++p) {
      if (count[p] >= part_faces[p]) continue;
      const double gap = want[p] - count[p];
      if (gap > best_gap) {
        best_gap = gap;
        best = p;
      }
    }
    if (best < 0) break;  // every face is a cluster already
    ++count[best];
    --left;
  }
  return count;
}

// Point where the line z + t·n meets triangle (a, b, c), as t and barycentrics.
bool line_triangle(const Eigen::Vector3d& z, const Eigen::Vector3d& n, const Eigen::Vector3d& a,
                   const Eigen::Vector3d& b, const Eigen::Vector3d& c, double& t, Eigen::Vector3d& bary) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d p = n.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-300) return false;
  const Eigen::Vector3d s = z - a;
  const double u = s.dot(p) / det;
  if (u < 0.0 || u > 1.0) return false;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = n.dot(q) / det;
  if (v < 0.0 || u + v > 1.0) return false;
  t = e2.dot(q) / det;
  bary = Eigen::Vector3d(1.0 - u - v, u, v);
  return true;
}

struct FacesByCluster {
  std::vector<std::int32_t> offsets, faces;
  std::span<const std::int32_t> of(std::int32_t c) const {
    return {faces.data() + offsets[c], faces.data() + offsets[c + 1]};
  }
};

FacesByCluster group_faces(std::span<const std::int32_t> label, std::int32_t m) {
  FacesByCluster g;
  g.offsets.assign(static_cast<std::size_t>(m) + 1, 0);
  for (const std::int32_t c : label) ++g.offsets[c + 1];
  for (std::int32_t c = 0; c < m; ++c) g.offsets[c + 1] += g.offsets[c];
  g.faces.resize(label.size());
  std::vector<std::int32_t> fill(g.offsets.begin(), g.offsets.end() - 1);
  for (std::size_t f = 0; f < label.size(); ++f) g.faces[fill[label[f]]++] = static_cast<std::int32_t>(f);
  return g;
}

// Lloyd steps (iii) and (iv): mass centroid (eq. 2), proxy normal and the
// constrained centroid (eq. 4) of every non-empty cluster.
void update_generators(const TriMesh& mesh, std::span<const std::int32_t> label, std::vector<Cluster>& clusters) {
  const auto m = static_cast<std::int32_t>(clusters.size());
  const FacesByCluster groups = group_faces(label, m);
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, m, 8), [&](const auto& range) {
    for (std::int32_t c = range.begin(); c != range.end(); ++c) {
      Cluster& cl = clusters[c];
      const auto faces = groups.of(c);
      cl.num_faces = static_cast<std::int32_t>(faces.size());
      if (faces.empty()) {
        cl.area_m2 = 0.0;
        continue;
      }
      Eigen::Vector3d weighted = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
      double area = 0.0;
      for (const std::int32_t f : faces) {
        const double a = mesh.face_areas()[f];
        weighted += a * mesh.centroid(f);
        normal += a * mesh.normal(f);
        area += a;
      }
      cl.area_m2 = area;
      cl.mass_centroid = area > 0.0 ? Eigen::Vector3d(weighted / area) : mesh.centroid(faces[0]);
      cl.normal = normal.norm() > 0.0 ? Eigen::Vector3d(normal.normalized()) : Eigen::Vector3d(mesh.normal(faces[0]));
      if (cl.normal.squaredNorm() == 0.0) cl.normal = Eigen::Vector3d::UnitZ();
      // Project the mass centroid onto the cluster's own faces along the proxy
      // normal; the nearest hit wins. No hit: the nearest face centroid.
      double best_t = std::numeric_limits<double>::infinity();
      std::int32_t best_face = -1;
      Eigen::Vector3d best_bary = Eigen::Vector3d::Constant(1.0 / 3.0);
      for (const std::int32_t f : faces) {
        double t;
        Eigen::Vector3d bary;
        if (line_triangle(cl.mass_centroid, cl.normal, mesh.vertex(mesh.faces()(f, 0)), mesh.vertex(mesh.faces()(f, 1)),
                          mesh.vertex(mesh.faces()(f, 2)), t, bary) &&
            std::abs(t) < best_t) {
          best_t = std::abs(t);
          best_face = f;
          best_bary = bary;
        }
      }
      if (best_face < 0) {
        double best_d2 = std::numeric_limits<double>::infinity();
        for (const std::int32_t f : faces) {
          const double d2 = (mesh.centroid(f) - cl.mass_centroid).squaredNorm();
          if (d2 < best_d2) {
            best_d2 = d2;
            best_face = f;
          }
        }
        best_bary = Eigen::Vector3d::Constant(1.0 / 3.0);
      }
      cl.generator_face = best_face;
      cl.generator_barycentric = best_bary;
      cl.generator = best_bary[0] * mesh.vertex(mesh.faces()(best_face, 0)) +
                     best_bary[1] * mesh.vertex(mesh.faces()(best_face, 1)) +
                     best_bary[2] * mesh.vertex(mesh.faces()(best_face, 2));
    }
  });
}

void place_generator_at_face(const TriMesh& mesh, std::int32_t face, Cluster& cl) {
  cl.generator_face = face;
  cl.generator_barycentric = Eigen::Vector3d::Constant(1.0 / 3.0);
  cl.generator = mesh.centroid(face);
  cl.normal = mesh.normal(face).squaredNorm() > 0 ? Eigen::Vector3d(mesh.normal(face)) : Eigen::Vector3d::UnitZ();
}

GeneratorSet generator_set(const std::vector<Cluster>& clusters) {
  GeneratorSet g;
  const auto m = static_cast<Eigen::Index>(clusters.size());
  g.points.resize(m, 3);
  g.normals.resize(m, 3);
  g.part.resize(clusters.size());
  for (Eigen::Index i = 0; i < m; ++i) {
    g.points.row(i) = clusters[i].generator.transpose();
    g.normals.row(i) = clusters[i].normal.transpose();
    g.part[i] = clusters[i].part;
  }
  return g;
}

// Per face, any generator of its part that is nearest in l2 (a warm start).
std::vector<std::int32_t> nearest_hints(const TriMesh& mesh, std::span<const std::int32_t> face_part,
                                        const GeneratorSet& g, std::int32_t num_parts) {
  std::vector<std::vector<std::int32_t>> members(num_parts);
  for (std::size_t i = 0; i < g.part.size(); ++i) members[g.part[i]].push_back(static_cast<std::int32_t>(i));
  std::vector<std::unique_ptr<detail::PointIndex>> index(num_parts);
  for (std::int32_t p = 0; p < num_parts; ++p) {
    std::vector<Eigen::Vector3d> pts;
    for (const auto i : members[p]) pts.push_back(g.points.row(i).transpose());
    index[p] = std::make_unique<detail::PointIndex>(std::move(pts));
  }
  std::vector<std::int32_t> hint(static_cast<std::size_t>(mesh.num_faces()));
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, mesh.num_faces(), 1024), [&](const auto& range) {
    for (std::int32_t f = range.begin(); f != range.end(); ++f) {
      const auto p = face_part[f];
      hint[f] = members[p][index[p]->nearest(mesh.centroid(f))];
    }
  });
  return hint;
}

// Area-weighted k-means++ (or uniform random) seeds within one part.
std::vector<std::int32_t> seed_part(const TriMesh& mesh, std::span<const std::int32_t> faces, std::int32_t k,
                                    CcvtInit init, std::mt19937_64& rng) {
  std::vector<std::int32_t> seeds;
  const auto n = faces.size();
  if (init == CcvtInit::kRandom) {
    // Partial Fisher-Yates on the face list: k distinct faces.
    std::vector<std::int32_t> pool(faces.begin(), faces.end());
    for (std::int32_t i = 0; i < k; ++i) {
      const auto j = i + static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n - i));
      std::swap(pool[i], pool[std::min(j, n - 1)]);
      seeds.push_back(pool[i]);
    }
    return seeds;
  }
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());
  std::vector<char> taken(n, 0);
  auto pick = [&](auto weight) {
    double total = 0.0;
    for (std::size_t i = 0; i < n; ++i) total += taken[i] ? 0.0 : weight(i);
    std::size_t chosen = n;
    if (total > 0.0) {
      double u = uniform01(rng) * total;
      for (std::size_t i = 0; i < n; ++i) {
        if (taken[i]) continue;
        u -= weight(i);
        chosen = i;
        if (u < 0.0) break;
      }
    }
    if (chosen == n || taken[chosen]) {  // all weights zero: first free face
      chosen = 0;
      while (taken[chosen]) ++chosen;
    }
    taken[chosen] = 1;
    return chosen;
  };
  for (std::int32_t s = 0; s < k; ++s) {
    const std::size_t chosen = s == 0 ? pick([&](std::size_t i) { return mesh.face_areas()[faces[i]]; })
                                      : pick([&](std::size_t i) { return mesh.face_areas()[faces[i]] * d2[i]; });
    seeds.push_back(faces[chosen]);
    const Eigen::Vector3d z = mesh.centroid(faces[chosen]);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        d2[i] = std::min(d2[i], (mesh.centroid(faces[i]) - z).squaredNorm());
      }
    });
  }
  return seeds;
}

// Re-seeds empty clusters: the face that pays the most in the largest cluster
// of the same part becomes the new generator.
std::int64_t reseed_empty(const TriMesh& mesh, std::span<const std::int32_t> label, const CcvtEnergy& energy,
                          std::vector<Cluster>& clusters) {
  std::int64_t reseeded = 0;
  const auto m = static_cast<std::int32_t>(clusters.size());
  for (std::int32_t c = 0; c < m; ++c) {
    if (clusters[c].num_faces > 0) continue;
    std::int32_t donor = -1;
    for (std::int32_t d = 0; d < m; ++d) {
      if (clusters[d].part != clusters[c].part || clusters[d].num_faces < 2) continue;
      if (donor < 0 || clusters[d].area_m2 > clusters[donor].area_m2) donor = d;
    }
    if (donor < 0) continue;
    std::int32_t worst = -1;
    double worst_cost = -1.0;
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
      if (label[f] != donor || f == clusters[donor].generator_face) continue;
      const double cost = energy.cost(mesh.centroid(f), mesh.normal(f), clusters[donor].generator, clusters[donor].normal);
      if (cost > worst_cost) {
        worst_cost = cost;
        worst = f;
      }
    }
    if (worst < 0) continue;
    place_generator_at_face(mesh, worst, clusters[c]);
    clusters[c].num_faces = 1;  // claimed; the next assignment gives it its faces
    ++reseeded;
  }
  return reseeded;
}

// Edge adjacency between faces (any edge, manifold or not), as pairs per edge.
template <typename Visit>
void for_each_adjacent_pair(const TriMesh& mesh, Visit visit) {
  for (std::int32_t e = 0; e < mesh.num_edges(); ++e) {
    const auto faces = mesh.edge_faces().row(e);
    for (std::size_t i = 1; i < faces.size(); ++i) visit(faces[0], faces[i], e);
  }
}

double edge_length(const TriMesh& mesh, std::int32_t e) {
  return (mesh.vertex(mesh.edge_vertices()(e, 0)) - mesh.vertex(mesh.edge_vertices()(e, 1))).norm();
}

// Makes every cluster edge-connected: a cluster keeps its largest piece (by
// area); every other piece joins the neighbouring cluster it shares the
// longest boundary with. Returns how many pieces moved.
std::int64_t connect_clusters(const TriMesh& mesh, std::vector<std::int32_t>& label, std::int32_t m) {
  std::int64_t merged = 0;
  const std::int32_t nf = mesh.num_faces();
  for (int round = 0; round < 1024; ++round) {
    detail::UnionFind pieces(nf);
    for_each_adjacent_pair(mesh, [&](std::int32_t a, std::int32_t b, std::int32_t) {
      if (label[a] == label[b]) pieces.unite(a, b);
    });
    std::vector<std::int32_t> root(nf);
    std::vector<double> piece_area(nf, 0.0);
    for (std::int32_t f = 0; f < nf; ++f) {
      root[f] = pieces.find(f);
      piece_area[root[f]] += mesh.face_areas()[f];
    }
    // Main piece of each cluster: largest area, ties to the smallest root.
    std::vector<std::int32_t> main_piece(m, -1);
    for (std::int32_t f = 0; f < nf; ++f) {
      const std::int32_t r = root[f];
      std::int32_t& best = main_piece[label[f]];
      if (best < 0 || piece_area[r] > piece_area[best] || (piece_area[r] == piece_area[best] && r < best)) best = r;
    }
    bool any_stray = false;
    for (std::int32_t f = 0; f < nf && !any_stray; ++f) any_stray = main_piece[label[f]] != root[f];
    if (!any_stray) return merged;
    // Shared boundary length of every stray piece with the main piece of each
    // neighbouring cluster. Strays that touch only other strays wait for a later
    // round, so two strays can never swap labels forever.
    std::vector<std::vector<std::pair<std::int32_t, double>>> contact(nf);
    for_each_adjacent_pair(mesh, [&](std::int32_t a, std::int32_t b, std::int32_t e) {
      if (label[a] == label[b]) return;
      const double len = edge_length(mesh, e);
      for (const auto& [mine, theirs] : {std::pair{a, b}, std::pair{b, a}}) {
        if (main_piece[label[mine]] == root[mine] || main_piece[label[theirs]] != root[theirs]) continue;
        auto& list = contact[root[mine]];
        const std::int32_t other = label[theirs];
        auto it = std::find_if(list.begin(), list.end(), [&](const auto& x) { return x.first == other; });
        if (it == list.end()) {
          list.emplace_back(other, len);
        } else {
          it->second += len;
        }
      }
    });
    std::vector<std::int32_t> target(nf, -1);
    for (std::int32_t r = 0; r < nf; ++r) {
      if (contact[r].empty()) continue;
      auto best = contact[r].front();
      for (const auto& x : contact[r]) {
        if (x.second > best.second || (x.second == best.second && x.first < best.first)) best = x;
      }
      target[r] = best.first;
      ++merged;
    }
    for (std::int32_t f = 0; f < nf; ++f) {
      if (target[root[f]] >= 0) label[f] = target[root[f]];
    }
  }
  throw Error(ErrorKind::kInternal, "segment_ccvt: clusters did not become connected in 1024 rounds");
}

// Gives every still-empty cluster one face taken from the largest cluster of
// its part: the face farthest (in steps) from the donor's generator face, a
// leaf of its breadth-first tree, so the donor stays connected.
void fill_empty(const TriMesh& mesh, std::vector<std::int32_t>& label, std::vector<Cluster>& clusters) {
  const auto m = static_cast<std::int32_t>(clusters.size());
  std::vector<std::int32_t> count(m, 0);
  for (const auto c : label) ++count[c];
  for (std::int32_t c = 0; c < m; ++c) {
    if (count[c] > 0) continue;
    std::int32_t donor = -1;
    for (std::int32_t d = 0; d < m; ++d) {
      if (clusters[d].part == clusters[c].part && count[d] >= 2 && (donor < 0 || count[d] > count[donor])) donor = d;
    }
    if (donor < 0) throw Error(ErrorKind::kInternal, "segment_ccvt: no cluster can give a face to an empty one");
    std::int32_t start = -1;
    for (std::int32_t f = 0; f < mesh.num_faces() && start < 0; ++f) {
      if (label[f] == donor) start = f;
    }
    std::vector<std::int32_t> queue{start};
    std::vector<char> seen(static_cast<std::size_t>(mesh.num_faces()), 0);
    seen[start] = 1;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::int32_t f = queue[q];
      for (int k = 0; k < 3; ++k) {
        for (const std::int32_t g : mesh.edge_faces().row(mesh.face_edges()(f, k))) {
          if (label[g] == donor && !seen[g]) {
            seen[g] = 1;
            queue.push_back(g);
          }
        }
      }
    }
    label[queue.back()] = c;
    --count[donor];
    count[c] = 1;
  }
}

}  // namespace

const char* to_string(CcvtMetric metric) {
  switch (metric) {
    case CcvtMetric::kL1n: return "l1n";
    case CcvtMetric::kL2n: return "l2n";
    case CcvtMetric::kL1: return "l1";
    case CcvtMetric::kL2: return "l2";
  }
  return "?";
}

CcvtMetric parse_metric(const std::string& text) {
  if (text == "l1n") return CcvtMetric::kL1n;
  if (text == "l2n") return CcvtMetric::kL2n;
  if (text == "l1") return CcvtMetric::kL1;
  if (text == "l2") return CcvtMetric::kL2;
  throw OptionError("--metric must be l1n, l2n, l1 or l2, not '" + text + "'");
}

const char* to_string(CcvtInit init) { return init == CcvtInit::kRandom ? "random" : "kmeans++"; }

std::int32_t clusters_for_nozzle(double area_m2, double nozzle_radius_m) {
  const double sigma_e = Nozzle{.radius_m = nozzle_radius_m}.footprint_m2();
  const double m = std::round(area_m2 / sigma_e);
  if (!(m < 2e9)) throw OptionError("the nozzle is too small for this part: more than 2e9 clusters");
  return std::max<std::int32_t>(1, static_cast<std::int32_t>(m));
}

double CcvtEnergy::cost(const Eigen::Vector3d& c, const Eigen::Vector3d& n, const Eigen::Vector3d& z,
                        const Eigen::Vector3d& nz) const {
  const Eigen::Vector3d d = c - z;
  switch (metric) {
    case CcvtMetric::kL1: return d.cwiseAbs().sum();
    case CcvtMetric::kL2: return d.norm();
    case CcvtMetric::kL1n:
    case CcvtMetric::kL2n: {
      const double dist = metric == CcvtMetric::kL1n ? d.cwiseAbs().sum() : d.norm();
      const double dot = n.dot(nz);
      const double beta = dot > alpha3 ? 1.0 : alpha4;                  // eq. 7
      return alpha2 / alpha1_m * dist + (1.0 - alpha2) * beta * (1.0 - dot) / 2.0;  // eq. 6 over a(τ)
    }
  }
  return 0.0;
}

double CcvtEnergy::energy(double area, double cost) const {
  return metric == CcvtMetric::kL1 || metric == CcvtMetric::kL2 ? area * cost * cost : area * cost;
}

double CcvtEnergy::distance_weight() const {
  return metric == CcvtMetric::kL1 || metric == CcvtMetric::kL2 ? 1.0 : alpha2 / alpha1_m;
}

Assignment assign_faces(const TriMesh& mesh, std::span<const std::int32_t> face_part, const GeneratorSet& g,
                        const CcvtEnergy& energy, std::span<const std::int32_t> hint, bool prune) {
  const std::int32_t nf = mesh.num_faces();
  const auto m = static_cast<std::int32_t>(g.part.size());
  std::int32_t num_parts = 0;
  for (const auto p : g.part) num_parts = std::max(num_parts, p + 1);
  for (const auto p : face_part) num_parts = std::max(num_parts, p + 1);
  std::vector<std::vector<std::int32_t>> members(num_parts);
  for (std::int32_t i = 0; i < m; ++i) members[g.part[i]].push_back(i);

  // Candidate lists: for generator i, the other generators of its part in
  // ascending distance D_ij (ties by index), at most kNeighbourListSize.
  std::vector<std::vector<std::pair<double, std::int32_t>>> near(m);
  if (prune) {
    for (std::int32_t p = 0; p < num_parts; ++p) {
      std::vector<Eigen::Vector3d> pts;
      for (const auto i : members[p]) pts.push_back(g.points.row(i).transpose());
      const detail::PointIndex index(pts);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, members[p].size(), 16), [&](const auto& range) {
        std::vector<std::size_t> found;
        std::vector<double> d2;
        for (std::size_t a = range.begin(); a != range.end(); ++a) {
          index.knn(pts[a], kNeighbourListSize + 1, found, d2);
          auto& list = near[members[p][a]];
          for (const std::size_t b : found) {
            if (b == a) continue;
            list.emplace_back((pts[b] - pts[a]).norm(), members[p][b]);
          }
          std::sort(list.begin(), list.end());
        }
      });
    }
  }

  Assignment out;
  out.label.resize(static_cast<std::size_t>(nf));
  std::vector<double> face_energy(static_cast<std::size_t>(nf));
  std::vector<std::int64_t> evals(static_cast<std::size_t>(nf));
  const double k = energy.distance_weight();
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, nf, 512), [&](const auto& range) {
    for (std::int32_t f = range.begin(); f != range.end(); ++f) {
      const Eigen::Vector3d c = mesh.centroid(f), n = mesh.normal(f);
      const auto& candidates = members[face_part[f]];
      std::int32_t best = -1;
      double best_cost = std::numeric_limits<double>::infinity();
      std::int64_t count = 0;
      auto consider = [&](std::int32_t j) {
        const double cost = energy.cost(c, n, g.points.row(j).transpose(), g.normals.row(j).transpose());
        ++count;
        if (cost < best_cost || (cost == best_cost && j < best)) {
          best_cost = cost;
          best = j;
        }
      };
      bool exhausted = true;
      if (prune && !hint.empty() && hint[f] >= 0 && g.part[hint[f]] == face_part[f]) {
        const std::int32_t i = hint[f];
        consider(i);
        const double di = (c - g.points.row(i).transpose()).norm();
        exhausted = false;
        const auto& list = near[i];
        std::size_t q = 0;
        for (; q < list.size(); ++q) {
          // cost_j ≥ k·‖c − z_j‖₂ ≥ k·(D_ij − ‖c − z_i‖₂); the slack absorbs rounding.
          const double bound = k * (list[q].first - di);
          if (bound > best_cost * (1.0 + 1e-12) + 1e-300) break;
          consider(list[q].second);
        }
        // Ran off the end of a truncated list without a proof: scan the part.
        exhausted = q == list.size() && list.size() + 1 < candidates.size();
      }
      if (exhausted) {
        for (const std::int32_t j : candidates) consider(j);
      }
      out.label[f] = best;
      face_energy[f] = energy.energy(mesh.face_areas()[f], best_cost);
      evals[f] = count;
    }
  });
  for (std::int32_t f = 0; f < nf; ++f) {
    out.energy += face_energy[f];
    out.evaluations += evals[f];
  }
  return out;
}

namespace {

// Per element, its set's number, sets numbered by their smallest element.
std::vector<std::int32_t> dense_labels(detail::UnionFind& sets, std::int32_t n, std::int32_t* count_out) {
  std::vector<std::int32_t> label(static_cast<std::size_t>(n));
  std::vector<std::int32_t> id(static_cast<std::size_t>(n), -1);
  std::int32_t count = 0;
  for (std::int32_t x = 0; x < n; ++x) {
    std::int32_t& l = id[sets.find(x)];
    if (l < 0) l = count++;
    label[x] = l;
  }
  if (count_out != nullptr) *count_out = count;
  return label;
}

}  // namespace

std::vector<std::int32_t> edge_connected_parts(const TriMesh& mesh, std::int32_t* num_parts) {
  detail::UnionFind sets(mesh.num_faces());
  for_each_adjacent_pair(mesh, [&](std::int32_t a, std::int32_t b, std::int32_t) { sets.unite(a, b); });
  return dense_labels(sets, mesh.num_faces(), num_parts);
}

void set_cluster_neighbors(const TriMesh& mesh, std::span<const std::int32_t> face_cluster,
                           std::span<Cluster> clusters) {
  std::vector<std::vector<std::int32_t>> neighbours(clusters.size());
  for_each_adjacent_pair(mesh, [&](std::int32_t a, std::int32_t b, std::int32_t) {
    if (face_cluster[a] != face_cluster[b]) {
      neighbours[face_cluster[a]].push_back(face_cluster[b]);
      neighbours[face_cluster[b]].push_back(face_cluster[a]);
    }
  });
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    auto& list = neighbours[c];
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    clusters[c].neighbors = std::move(list);
  }
}

std::vector<std::int32_t> smooth_regions(const TriMesh& mesh, double feature_angle_rad, double min_area_m2,
                                         std::int32_t* num_regions) {
  const std::int32_t nf = mesh.num_faces();
  const double cos_feature = std::cos(feature_angle_rad);
  auto smooth = [&](std::int32_t a, std::int32_t b) {
    // A zero-area face has no normal: it joins whatever it touches.
    const Eigen::Vector3d na = mesh.normal(a), nb = mesh.normal(b);
    return na.squaredNorm() < 0.5 || nb.squaredNorm() < 0.5 || na.dot(nb) >= cos_feature;
  };
  detail::UnionFind sets(nf);
  for_each_adjacent_pair(mesh, [&](std::int32_t a, std::int32_t b, std::int32_t) {
    if (smooth(a, b)) sets.unite(a, b);
  });
  // Regions smaller than min_area_m2 (a chamfer strip, a scan's spike) join
  // the neighbour region they share the longest boundary with, smallest
  // first, until none is left or a small one has no neighbour (a whole part).
  for (int round = 0; round < 64; ++round) {
    std::vector<double> area(static_cast<std::size_t>(nf), 0.0);
    for (std::int32_t f = 0; f < nf; ++f) area[sets.find(f)] += mesh.face_areas()(f);
    // Per small root, its boundary length with each neighbouring root.
    std::map<std::pair<std::int32_t, std::int32_t>, double> boundary;
    for_each_adjacent_pair(mesh, [&](std::int32_t a, std::int32_t b, std::int32_t e) {
      const std::int32_t ra = sets.find(a), rb = sets.find(b);
      if (ra == rb) return;
      if (area[ra] < min_area_m2) boundary[{ra, rb}] += edge_length(mesh, e);
      if (area[rb] < min_area_m2) boundary[{rb, ra}] += edge_length(mesh, e);
    });
    if (boundary.empty()) break;
    std::map<std::int32_t, std::pair<double, std::int32_t>> best;  // small root -> (boundary, neighbour)
    for (const auto& [key, length] : boundary) {
      auto [it, inserted] = best.try_emplace(key.first, length, key.second);
      if (!inserted && length > it->second.first) it->second = {length, key.second};
    }
    std::vector<std::pair<double, std::int32_t>> order;  // smallest region first
    for (const auto& [root, target] : best) order.emplace_back(area[root], root);
    std::sort(order.begin(), order.end());
    std::int64_t merged = 0;
    for (const auto& [a, root] : order) {
      // A region that grew in this round is measured again in the next.
      if (sets.find(root) != root) continue;
      sets.unite(root, best[root].second);
      ++merged;
    }
    if (merged == 0) break;
  }
  return dense_labels(sets, nf, num_regions);
}

std::vector<std::uint8_t> unreached_faces(const TriMesh& mesh, std::span<const std::int32_t> face_cluster,
                                          std::span<const Cluster> clusters, double unreach_angle_rad) {
  const double cos0 = std::cos(unreach_angle_rad);
  std::vector<std::uint8_t> out(mesh.num_faces(), 0);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    out[f] = mesh.normal(f).dot(clusters[face_cluster[f]].normal) < cos0 ? 1 : 0;
  }
  return out;
}

SegmentationMetrics segmentation_metrics(const TriMesh& mesh, std::span<const std::int32_t> face_cluster,
                                         std::span<const Cluster> clusters, double sigma_e_m2,
                                         double unreach_angle_rad) {
  SegmentationMetrics r;
  r.sigma_e_m2 = sigma_e_m2;
  const auto m = static_cast<double>(clusters.size());
  if (clusters.empty()) return r;
  double mean = 0.0;
  for (const auto& c : clusters) mean += c.area_m2;
  mean /= m;
  double var = 0.0;
  for (const auto& c : clusters) var += (c.area_m2 - mean) * (c.area_m2 - mean);
  r.area_sd_m2 = std::sqrt(var / m);
  r.rsd_pct = sigma_e_m2 > 0.0 ? 100.0 * r.area_sd_m2 / sigma_e_m2 : 0.0;
  const std::vector<std::uint8_t> unreached = unreached_faces(mesh, face_cluster, clusters, unreach_angle_rad);
  double unreached_area = 0.0;
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    if (unreached[f]) {
      ++r.f_unreach_faces;
      unreached_area += mesh.face_areas()[f];
    }
  }
  r.f_unreach_pct = 100.0 * static_cast<double>(r.f_unreach_faces) / mesh.num_faces();
  r.f_unreach_area_pct = mesh.total_area() > 0 ? 100.0 * unreached_area / mesh.total_area() : 0.0;
  return r;
}

Segmentation segment_ccvt(const TriMesh& mesh, const CcvtOptions& options) {
  validate(mesh, options);
  Segmentation seg;
  const auto t_init = Clock::now();
  const std::int32_t nf = mesh.num_faces();
  const double disc = Nozzle{.radius_m = options.nozzle_radius_m}.footprint_m2();
  const std::vector<std::int32_t> face_part =
      options.feature_angle_rad > 0.0
          ? smooth_regions(mesh, options.feature_angle_rad, options.min_region_discs * disc, &seg.num_parts)
          : edge_connected_parts(mesh, &seg.num_parts);
  seg.num_clusters_requested =
      options.num_clusters > 0
          ? options.num_clusters
          : clusters_for_nozzle(options.clusters_per_disc * mesh.total_area(), options.nozzle_radius_m);
  if (seg.num_clusters_requested > nf) {
    seg.warnings.push_back("the nozzle asks for " + std::to_string(seg.num_clusters_requested) +
                           " clusters but the mesh has only " + std::to_string(nf) +
                           " faces: one cluster per face; faces are larger than the nozzle footprint, remesh the "
                           "part finer or check its units");
    seg.num_clusters_requested = nf;
  } else if (seg.num_clusters_requested * 3 > nf) {
    seg.warnings.push_back("fewer than 3 faces per cluster on average: the mesh is coarse for this nozzle, and "
                           "cluster areas follow the faces more than the energy; remesh the part finer");
  }
  seg.alpha1_m = options.alpha1_m > 0.0 ? options.alpha1_m : mesh.diagonal() / 6.0;
  if (!(seg.alpha1_m > 0.0)) throw OptionError("segment_ccvt: the mesh has zero extent, so alpha1 = diagonal/6 is 0");
  const CcvtEnergy energy{options.metric, seg.alpha1_m, options.alpha2, options.alpha3, options.alpha4};

  // Step (i): seeds, per part.
  std::vector<std::vector<std::int32_t>> part_faces(seg.num_parts);
  std::vector<double> part_area(seg.num_parts, 0.0);
  for (std::int32_t f = 0; f < nf; ++f) {
    part_faces[face_part[f]].push_back(f);
    part_area[face_part[f]] += mesh.face_areas()[f];
  }
  std::vector<std::int32_t> part_count(seg.num_parts);
  for (std::int32_t p = 0; p < seg.num_parts; ++p) part_count[p] = static_cast<std::int32_t>(part_faces[p].size());
  const std::vector<std::int32_t> per_part = clusters_per_part(part_area, part_count, seg.num_clusters_requested);
  std::mt19937_64 rng(options.seed);
  std::vector<Cluster>& clusters = seg.clusters;
  for (std::int32_t p = 0; p < seg.num_parts; ++p) {
    for (const std::int32_t face : seed_part(mesh, part_faces[p], per_part[p], options.init, rng)) {
      Cluster c;
      c.id = static_cast<std::int32_t>(clusters.size());
      c.part = p;
      place_generator_at_face(mesh, face, c);
      clusters.push_back(c);
    }
  }
  const auto m = static_cast<std::int32_t>(clusters.size());
  if (m > seg.num_clusters_requested) {
    seg.warnings.push_back("the mesh has " + std::to_string(seg.num_parts) + " separate parts, more than the " +
                           std::to_string(seg.num_clusters_requested) + " clusters asked for: one cluster per part");
  }
  std::vector<std::int32_t> label = nearest_hints(mesh, face_part, generator_set(clusters), seg.num_parts);
  seg.seconds_init = seconds_since(t_init);

  // Steps (ii)-(v): Lloyd iterations.
  const auto t_lloyd = Clock::now();
  std::vector<std::int32_t> best_label;
  for (std::int32_t it = 0; it < options.max_iterations; ++it) {
    Assignment a = assign_faces(mesh, face_part, generator_set(clusters), energy, label, true);
    seg.cost_evaluations += a.evaluations;
    const bool unchanged = it > 0 && a.label == label;
    label = std::move(a.label);
    seg.energy_history.push_back(a.energy);
    // The centroid update does not minimise the l1 + normal energy, so E can
    // rise again; keep the best assignment seen.
    if (it == 0 || a.energy < seg.energy) {
      seg.energy = a.energy;
      seg.best_iteration = it;
      best_label = label;
    }
    seg.iterations = it + 1;
    update_generators(mesh, label, clusters);
    seg.reseeded_clusters += reseed_empty(mesh, label, energy, clusters);
    const std::size_t h = seg.energy_history.size();
    const bool small_change = h >= 2 && std::abs(seg.energy_history[h - 1] - seg.energy_history[h - 2]) <=
                                            options.tolerance * std::abs(seg.energy_history[h - 2]);
    if (unchanged || small_change) {
      seg.converged = true;
      break;
    }
    if (options.on_progress) options.on_progress(static_cast<double>(it + 1) / options.max_iterations);
  }
  seg.seconds_lloyd = seconds_since(t_lloyd);
  if (!seg.converged) {
    seg.warnings.push_back("Lloyd iterations stopped at --max-iterations " + std::to_string(options.max_iterations) +
                           " before the energy settled (last relative change above --tolerance)");
  }

  // Connected clusters, exactly m of them, and their final generators, from
  // the best assignment.
  const auto t_connect = Clock::now();
  label = std::move(best_label);
  seg.merged_pieces = connect_clusters(mesh, label, m);
  update_generators(mesh, label, clusters);
  bool any_empty = std::any_of(clusters.begin(), clusters.end(), [](const Cluster& c) { return c.num_faces == 0; });
  if (any_empty) {
    fill_empty(mesh, label, clusters);
    seg.merged_pieces += connect_clusters(mesh, label, m);
    update_generators(mesh, label, clusters);
  }
  for (std::int32_t c = 0; c < m; ++c) clusters[c].id = c;
  set_cluster_neighbors(mesh, label, clusters);
  seg.face_cluster = std::move(label);
  // σe is the nozzle's footprint when it set m (paper §III); with m given, the
  // area a cluster should have, A / m.
  const double sigma_e = options.num_clusters > 0 ? mesh.total_area() / m
                                                  : Nozzle{.radius_m = options.nozzle_radius_m}.footprint_m2();
  seg.metrics = segmentation_metrics(mesh, seg.face_cluster, clusters, sigma_e, options.unreach_angle_rad);
  seg.seconds_connect = seconds_since(t_connect);
  return seg;
}

}  // namespace coverpath
