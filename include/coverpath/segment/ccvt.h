#pragma once
//! \file ccvt.h
//! Stage 2: constrained centroidal Voronoi tessellation of the surface into m
//! connected, nearly equal-area, low-curvature clusters (paper §II-A, eq. 1–8).

#include "coverpath/core/nozzle.h"
#include "coverpath/core/tri_mesh.h"

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace coverpath {

//! The energy a face pays to belong to a generator.
enum class CcvtMetric {
  kL1n,  //!< eq. 6 with the l1 distance plus the normal cost (the paper's method, default)
  kL2n,  //!< eq. 6 with the l2 distance plus the normal cost
  kL1,   //!< eq. 3 with the l1 norm, distance only (plain CVT)
  kL2,   //!< eq. 3, the classic CVT energy a·‖c − z‖²
};
const char* to_string(CcvtMetric metric);
//! Parses "l1n", "l2n", "l1", "l2"; throws OptionError otherwise.
CcvtMetric parse_metric(const std::string& text);

//! How the m initial generators are chosen (Lloyd step i).
enum class CcvtInit {
  kKMeansPlusPlus,  //!< area-weighted k-means++ on face centroids (default: lower final energy)
  kRandom,          //!< m face centroids drawn uniformly, as in the paper
};
const char* to_string(CcvtInit init);

//! Options of segment_ccvt. Lengths in metres, angles in radians.
struct CcvtOptions {
  //! m; 0 means m = round(k·A / σe) with σe = π·nozzle_radius_m² and k =
  //! clusters_per_disc (paper §III: k = 1).
  std::int32_t num_clusters = 0;
  //! k above. The hexagonal covering of a plane needs 2π/(3√3) ≈ 1.209 discs
  //! per disc area (docs/metrics.md).
  double clusters_per_disc = 1.0;
  //! When positive, clusters do not straddle edges whose dihedral angle (the
  //! angle between the two faces' normals) exceeds it: the surface is cut
  //! into smooth regions along such edges, and each region is segmented on
  //! its own, as separate parts are. 0: off (the paper).
  double feature_angle_rad = 0.0;
  //! Smooth regions smaller than this many nozzle discs (σe) join the
  //! neighbouring region they share the longest boundary with.
  double min_region_discs = 0.25;
  double nozzle_radius_m = Nozzle::kDefaultRadius;  //!< r_c = 5·√2 mm
  CcvtMetric metric = CcvtMetric::kL1n;
  double alpha1_m = 0.0;         //!< α1 (eq. 6); 0 means d_dgn / 6, the bounding-box diagonal over 6
  double alpha2 = 0.93;          //!< α2 ∈ [0, 1]: weight of the distance against the normal cost
  double alpha3 = 1.0 / 1.9;     //!< α3 ∈ (−1, 1): n(τ)·n_i above it costs β = 1 ...
  double alpha4 = 7.0;           //!< ... and at or below it β = α4 > 1 (eq. 7)
  CcvtInit init = CcvtInit::kKMeansPlusPlus;
  std::int32_t max_iterations = 100;
  double tolerance = 1e-4;       //!< stop when |ΔE| / E falls below this
  std::uint64_t seed = 1;
  double unreach_angle_rad = Nozzle::kDefaultMaxAngle;  //!< θ0 = π/3 for F_unreach
  //! Called after each Lloyd iteration with the fraction of max_iterations done.
  std::function<void(double)> on_progress = {};
};

//! One cluster V_i and its generator z_i.
struct Cluster {
  std::int32_t id = 0;
  Eigen::Vector3d generator = Eigen::Vector3d::Zero();   //!< z_i, on the surface (m)
  std::int32_t generator_face = -1;                      //!< the face z_i lies on
  Eigen::Vector3d generator_barycentric = Eigen::Vector3d::Zero();  //!< z_i in that face's corners
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();     //!< proxy normal: unit area-weighted face normal
  Eigen::Vector3d mass_centroid = Eigen::Vector3d::Zero();  //!< eq. 2, generally off the surface
  double area_m2 = 0.0;
  std::int32_t num_faces = 0;
  std::int32_t part = 0;  //!< the edge-connected mesh component it lies on (the smooth region, with a feature angle)
  std::vector<std::int32_t> neighbors;                   //!< clusters sharing an edge, ascending
  //! A fill-in viewpoint's cluster (view/fill_in.h): the faces its shot is
  //! first to blow; `normal` is that shot's ray, not a mean of its faces.
  bool fill_in = false;
  //! A fill-in shot closer than the nozzle's standoff r_s (where r_s is
  //! blocked); its footprint is then Nozzle::radius_at this. 0: at r_s.
  double standoff_m = 0.0;
};

//! Quality figures of a segmentation (also reported by the metrics stage).
struct SegmentationMetrics {
  double sigma_e_m2 = 0.0;         //!< σe, the expected area per cluster: π r_c², or A / m when m was given
  double area_sd_m2 = 0.0;         //!< standard deviation of cluster areas
  double rsd_pct = 0.0;            //!< 100 · SD / σe
  double f_unreach_pct = 0.0;      //!< share of faces (by count) more than θ0 off their cluster normal
  double f_unreach_area_pct = 0.0; //!< the same share by area
  std::int64_t f_unreach_faces = 0;
};

//! The result of segment_ccvt.
struct Segmentation {
  std::vector<std::int32_t> face_cluster;  //!< #F labels in [0, m)
  std::vector<Cluster> clusters;           //!< m clusters, id = index
  std::vector<double> energy_history;      //!< E (eq. 5) after each assignment
  double energy = 0.0;                     //!< the lowest E seen; its assignment is the one returned
  std::int32_t best_iteration = 0;         //!< index in energy_history of that assignment
  std::int32_t iterations = 0;
  bool converged = false;
  std::int32_t num_clusters_requested = 0; //!< m asked for (or derived from the nozzle)
  std::int32_t num_parts = 0;              //!< edge-connected components of the mesh
  std::int64_t merged_pieces = 0;          //!< disconnected pieces merged into a neighbour
  std::int64_t reseeded_clusters = 0;      //!< empty clusters re-seeded during Lloyd
  std::int64_t cost_evaluations = 0;       //!< ξ evaluations over all assignments
  double alpha1_m = 0.0;                   //!< α1 actually used
  std::vector<std::string> warnings;       //!< things the user should know (m capped, coarse mesh)
  SegmentationMetrics metrics;
  double seconds_init = 0.0, seconds_lloyd = 0.0, seconds_connect = 0.0;
};

//! Segments the mesh (paper §II-A). Each edge-connected part of the mesh gets
//! its own clusters, in proportion to its area and at least one, so a mesh with
//! more parts than m gets one cluster per part (num_clusters_requested tells).
//! Every face lands in exactly one cluster and every cluster is edge-connected.
//! Deterministic for a seed, whatever the thread count.
//! Throws OptionError for m = 0 with no nozzle, m > #F, α2 ∉ [0,1], α3 ∉ (−1,1),
//! α4 ≤ 1, a non-positive α1 or nozzle radius, or max_iterations < 1.
Segmentation segment_ccvt(const TriMesh& mesh, const CcvtOptions& options = {});

//! m = round(A / (π r_c²)), at least 1.
std::int32_t clusters_for_nozzle(double area_m2, double nozzle_radius_m);

//! The per-face cost ξ(z_i, τ) / a(τ) of eq. 6 (or the distance of eq. 3).
//! The face area factors out of the argmin of eq. 8, so assignment compares these.
struct CcvtEnergy {
  CcvtMetric metric = CcvtMetric::kL1n;
  double alpha1_m = 1.0, alpha2 = 0.93, alpha3 = 1.0 / 1.9, alpha4 = 7.0;

  //! Cost of a face with centroid c and unit normal n for generator (z, nz).
  double cost(const Eigen::Vector3d& c, const Eigen::Vector3d& n, const Eigen::Vector3d& z,
              const Eigen::Vector3d& nz) const;
  //! The face's share of E: a·cost for l1n/l2n, a·distance² for l1/l2.
  double energy(double area, double cost) const;
  //! Weight k with cost ≥ k·‖c − z‖₂, used to prune (α2/α1, or 1 for plain CVT).
  double distance_weight() const;
};

//! Generators as the assignment step sees them.
struct GeneratorSet {
  Vectors3 points;                 //!< m by 3
  Vectors3 normals;                //!< m by 3 unit normals
  std::vector<std::int32_t> part;  //!< per generator, the mesh part it serves
};

//! Result of one assignment step (eq. 8).
struct Assignment {
  std::vector<std::int32_t> label;  //!< per face, argmin generator (ties: the smaller index)
  double energy = 0.0;              //!< E of eq. 5
  std::int64_t evaluations = 0;     //!< cost evaluations spent
};

//! Assigns every face to its cheapest generator of the same part. With
//! `prune`, each face starts from `hint` (its previous generator, or any
//! generator of its part) and visits only generators that the triangle
//! inequality cannot rule out; the result is identical to the naive scan.
Assignment assign_faces(const TriMesh& mesh, std::span<const std::int32_t> face_part, const GeneratorSet& generators,
                        const CcvtEnergy& energy, std::span<const std::int32_t> hint, bool prune = true);

//! Edge-connected components of the mesh (faces sharing any edge), per face,
//! numbered by their smallest face.
std::vector<std::int32_t> edge_connected_parts(const TriMesh& mesh, std::int32_t* num_parts = nullptr);

//! Per face, its smooth region: faces joined across every edge whose two
//! faces' normals are within `feature_angle_rad` (zero-area faces join any
//! neighbour); regions under `min_area_m2` then join the neighbouring region
//! they share the longest boundary with. Numbered by their smallest face.
std::vector<std::int32_t> smooth_regions(const TriMesh& mesh, double feature_angle_rad, double min_area_m2,
                                         std::int32_t* num_regions = nullptr);

//! Sets every cluster's `neighbors`: the clusters it shares an edge with, ascending.
void set_cluster_neighbors(const TriMesh& mesh, std::span<const std::int32_t> face_cluster,
                           std::span<Cluster> clusters);

//! Per face, 1 when its normal is more than `unreach_angle_rad` (θ0) from its
//! cluster's proxy normal: the faces F_unreach counts.
std::vector<std::uint8_t> unreached_faces(const TriMesh& mesh, std::span<const std::int32_t> face_cluster,
                                          std::span<const Cluster> clusters, double unreach_angle_rad);

//! Area SD, RSD (= SD / σe) and F_unreach of a labelling with its cluster normals.
SegmentationMetrics segmentation_metrics(const TriMesh& mesh, std::span<const std::int32_t> face_cluster,
                                         std::span<const Cluster> clusters, double sigma_e_m2,
                                         double unreach_angle_rad);

}  // namespace coverpath
