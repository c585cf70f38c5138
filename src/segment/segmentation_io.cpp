#include "coverpath/segment/segmentation_io.h"

#include "coverpath/core/exceptions.h"
#include "../io/detail/binary_out.h"

#include <cmath>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <numeric>
#include <set>

namespace coverpath {
namespace {

using detail::append_binary;

}  // namespace

Json segmentation_to_json(const Segmentation& seg, const CcvtOptions& options, std::span<const std::int32_t> original_face,
                          std::int64_t num_file_faces) {
  Json j;
  j["num_clusters"] = seg.clusters.size();
  j["num_clusters_requested"] = seg.num_clusters_requested;
  j["num_parts"] = seg.num_parts;
  j["metric"] = to_string(options.metric);
  j["parameters"] = {{"alpha1_m", seg.alpha1_m},
                     {"alpha2", options.alpha2},
                     {"alpha3", options.alpha3},
                     {"alpha4", options.alpha4},
                     {"nozzle_radius_m", options.nozzle_radius_m},
                     {"init", to_string(options.init)},
                     {"seed", options.seed},
                     {"max_iterations", options.max_iterations},
                     {"tolerance", options.tolerance},
                     {"unreach_angle_rad", options.unreach_angle_rad}};
  // Beyond the paper: present only when used, so a paper run's file is as before.
  if (options.clusters_per_disc != 1.0) j["parameters"]["clusters_per_disc"] = options.clusters_per_disc;
  if (options.feature_angle_rad > 0.0) {
    j["parameters"]["feature_angle_rad"] = options.feature_angle_rad;
    j["parameters"]["min_region_discs"] = options.min_region_discs;
  }
  j["iterations"] = seg.iterations;
  j["energy"] = seg.energy;
  j["best_iteration"] = seg.best_iteration;
  j["converged"] = seg.converged;
  j["merged_pieces"] = seg.merged_pieces;
  j["reseeded_clusters"] = seg.reseeded_clusters;
  j["warnings"] = seg.warnings;
  j["metrics"] = {{"sigma_e_m2", seg.metrics.sigma_e_m2},
                  {"area_sd_m2", seg.metrics.area_sd_m2},
                  {"rsd_pct", seg.metrics.rsd_pct},
                  {"f_unreach_pct", seg.metrics.f_unreach_pct},
                  {"f_unreach_area_pct", seg.metrics.f_unreach_area_pct},
                  {"f_unreach_faces", seg.metrics.f_unreach_faces}};
  j["energy_history"] = seg.energy_history;
  Json clusters = Json::array();
  for (const Cluster& c : seg.clusters) {
    clusters.push_back({{"id", c.id},
                        {"generator", json_vec3(c.generator)},
                        {"generator_face", original_face.empty() ? c.generator_face : original_face[c.generator_face]},
                        {"generator_barycentric", json_vec3(c.generator_barycentric)},
                        {"normal", json_vec3(c.normal)},
                        {"mass_centroid", json_vec3(c.mass_centroid)},
                        {"area_m2", c.area_m2},
                        {"num_faces", c.num_faces},
                        {"part", c.part},
                        {"neighbors", c.neighbors}});
    if (c.fill_in) clusters.back()["fill_in"] = true;
    if (c.standoff_m > 0.0) clusters.back()["standoff_m"] = c.standoff_m;
  }
  j["clusters"] = std::move(clusters);
  if (original_face.empty()) {
    j["face_cluster"] = seg.face_cluster;
  } else {
    std::vector<std::int32_t> by_file(static_cast<std::size_t>(num_file_faces), -1);
    for (std::size_t f = 0; f < seg.face_cluster.size(); ++f) by_file[original_face[f]] = seg.face_cluster[f];
    j["face_cluster"] = std::move(by_file);
  }
  return j;
}

Segmentation segmentation_from_json(const std::filesystem::path& path, const TriMesh& mesh,
                                    std::span<const std::int32_t> original_face, std::int64_t num_file_faces) {
  auto fail = [&](const std::string& problem) -> void {
    throw InputError(ErrorKind::kMalformedFile, path.string() + ": " + problem);
  };
  std::ifstream in(path);
  if (!in) throw InputError(ErrorKind::kFileNotFound, path.string() + ": cannot open the segmentation file");
  Json j;
  try {
    j = Json::parse(in);
  } catch (const std::exception& e) {
    fail(std::string("is not valid JSON: ") + e.what());
  }
  Segmentation seg;
  try {
    const auto labels = j.at("face_cluster").get<std::vector<std::int32_t>>();
    const std::int64_t file_faces = num_file_faces >= 0 ? num_file_faces : mesh.num_faces();
    if (static_cast<std::int64_t>(labels.size()) != file_faces) {
      fail("has " + std::to_string(labels.size()) + " face labels but the mesh has " + std::to_string(file_faces) +
           " faces; it was written for another mesh (or other --repair)");
    }
    const auto& clusters = j.at("clusters");
    const auto m = static_cast<std::int32_t>(clusters.size());
    if (m == 0) fail("has no clusters");
    // file face -> mesh face
    std::vector<std::int32_t> to_mesh(static_cast<std::size_t>(file_faces), -1);
    for (std::int32_t f = 0; f < mesh.num_faces(); ++f) to_mesh[original_face.empty() ? f : original_face[f]] = f;
    seg.face_cluster.resize(static_cast<std::size_t>(mesh.num_faces()));
    for (std::int64_t ff = 0; ff < file_faces; ++ff) {
      const std::int32_t f = to_mesh[ff];
      if (f < 0) continue;
      const std::int32_t c = labels[ff];
      if (c < 0 || c >= m) fail("face " + std::to_string(ff) + " has cluster " + std::to_string(c) + ", not in 0.." + std::to_string(m - 1));
      seg.face_cluster[f] = c;
    }
    seg.clusters.resize(m);
    for (std::int32_t c = 0; c < m; ++c) {
      const auto& jc = clusters[c];
      Cluster& cl = seg.clusters[c];
      cl.id = c;
      const auto g = jc.at("generator").get<std::array<double, 3>>();
      const auto n = jc.at("normal").get<std::array<double, 3>>();
      const auto b = jc.at("generator_barycentric").get<std::array<double, 3>>();
      cl.generator = Eigen::Vector3d(g[0], g[1], g[2]);
      const Eigen::Vector3d normal(n[0], n[1], n[2]);
      cl.generator_barycentric = Eigen::Vector3d(b[0], b[1], b[2]);
      const std::string name = "cluster " + std::to_string(c);
      if (!normal.allFinite() || !(normal.norm() > 1e-6)) fail(name + " has a normal that is not a direction");
      cl.normal = normal.normalized();
      // A whole number in range: nlohmann stores 1e30 (or 30 digits) as a
      // float, whose conversion to an integer would overflow.
      const auto& face_value = jc.at("generator_face");
      if (!face_value.is_number_integer()) fail(name + " has an invalid generator_face (not a face index)");
      const auto file_face = face_value.get<std::int64_t>();
      if (file_face < 0 || file_face >= file_faces || to_mesh[file_face] < 0) fail(name + " has an invalid generator_face");
      cl.generator_face = to_mesh[file_face];
      // The generator must be the point its barycentrics give on its face.
      const Eigen::Vector3d& w = cl.generator_barycentric;
      const auto corners = mesh.faces().row(cl.generator_face);
      const Eigen::Vector3d on_face =
          w[0] * mesh.vertex(corners[0]) + w[1] * mesh.vertex(corners[1]) + w[2] * mesh.vertex(corners[2]);
      const double slack = 1e-6 * std::max(mesh.diagonal(), 1e-9);
      if (!w.allFinite() || w.minCoeff() < -1e-6 || std::abs(w.sum() - 1.0) > 1e-6 || !cl.generator.allFinite() ||
          !((cl.generator - on_face).norm() <= slack)) {
        fail(name + "'s generator is not the point its generator_barycentric give on its generator_face");
      }
      cl.fill_in = jc.value("fill_in", false);
      cl.standoff_m = jc.value("standoff_m", 0.0);
      if (!(cl.standoff_m >= 0.0) || !std::isfinite(cl.standoff_m)) {
        fail("cluster " + std::to_string(c) + " has a standoff_m that is not a length (0 or more metres)");
      }
      if (seg.face_cluster[cl.generator_face] != c) fail("the generator of cluster " + std::to_string(c) + " lies on a face of another cluster");
    }
    seg.iterations = j.value("iterations", 0);
    seg.converged = j.value("converged", false);
    seg.energy_history = j.value("energy_history", std::vector<double>{});
    seg.num_clusters_requested = j.value("num_clusters_requested", m);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    fail(std::string("lacks a key or has a wrong type: ") + e.what());
  }
  // Derived data from the labels and the mesh.
  const auto m = static_cast<std::int32_t>(seg.clusters.size());
  const std::vector<std::int32_t> part = edge_connected_parts(mesh, &seg.num_parts);
  std::vector<std::set<std::int32_t>> neighbours(m);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    Cluster& cl = seg.clusters[seg.face_cluster[f]];
    cl.area_m2 += mesh.face_areas()[f];
    ++cl.num_faces;
  }
  for (std::int32_t e = 0; e < mesh.num_edges(); ++e) {
    const auto faces = mesh.edge_faces().row(e);
    for (std::size_t a = 0; a < faces.size(); ++a)
      for (std::size_t b = 0; b < faces.size(); ++b) {
        const auto ca = seg.face_cluster[faces[a]], cb = seg.face_cluster[faces[b]];
        if (ca != cb) neighbours[ca].insert(cb);
      }
  }
  for (std::int32_t c = 0; c < m; ++c) {
    seg.clusters[c].part = part[seg.clusters[c].generator_face];
    seg.clusters[c].neighbors.assign(neighbours[c].begin(), neighbours[c].end());
  }
  return seg;
}

std::vector<std::array<std::uint8_t, 3>> cluster_colours(const Segmentation& seg) {
  // A palette of well-separated hues; greedy colouring of the cluster graph.
  static constexpr std::uint8_t palette[][3] = {
      {230, 25, 75},  {60, 180, 75},   {255, 225, 25}, {0, 130, 200},  {245, 130, 48},  {145, 30, 180},
      {70, 240, 240}, {240, 50, 230},  {210, 245, 60}, {250, 190, 212}, {0, 128, 128},  {220, 190, 255},
      {170, 110, 40}, {255, 250, 200}, {128, 0, 0},    {170, 255, 195}, {128, 128, 0},  {255, 215, 180},
      {0, 0, 128},    {128, 128, 128}};
  constexpr int kPalette = sizeof(palette) / sizeof(palette[0]);
  const auto m = seg.clusters.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return seg.clusters[a].neighbors.size() > seg.clusters[b].neighbors.size();
  });
  std::vector<int> colour(m, -1);
  for (const std::size_t c : order) {
    std::vector<char> used(kPalette + 64, 0);
    for (const auto nb : seg.clusters[c].neighbors) {
      if (colour[nb] >= 0 && colour[nb] < static_cast<int>(used.size())) used[colour[nb]] = 1;
    }
    int k = 0;
    while (used[k]) ++k;
    colour[c] = k;
  }
  std::vector<std::array<std::uint8_t, 3>> out(m);
  for (std::size_t c = 0; c < m; ++c) {
    const int k = colour[c];
    if (k < kPalette) {
      out[c] = {palette[k][0], palette[k][1], palette[k][2]};
    } else {  // beyond the palette: a deterministic darker variant
      const auto& p = palette[k % kPalette];
      out[c] = {static_cast<std::uint8_t>(p[0] / 2), static_cast<std::uint8_t>(p[1] / 2),
                static_cast<std::uint8_t>(p[2] / 2)};
    }
  }
  return out;
}

std::string clusters_ply(const TriMesh& mesh, const Segmentation& seg) {
  const auto colours = cluster_colours(seg);
  std::string out =
      "ply\nformat binary_little_endian 1.0\ncomment coverpath clusters.ply: per-face cluster id and colour\n"
      "element vertex " +
      std::to_string(mesh.num_vertices()) +
      "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(mesh.num_faces()) +
      "\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property int cluster\nend_header\n";
  out.reserve(out.size() + 12 * static_cast<std::size_t>(mesh.num_vertices()) + 20 * static_cast<std::size_t>(mesh.num_faces()));
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k) append_binary(out, static_cast<float>(mesh.vertices()(v, k)));
  }
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    append_binary<std::uint8_t>(out, 3);
    for (int k = 0; k < 3; ++k) append_binary<std::int32_t>(out, mesh.faces()(f, k));
    const auto& c = colours[seg.face_cluster[f]];
    append_binary(out, c[0]);
    append_binary(out, c[1]);
    append_binary(out, c[2]);
    append_binary<std::int32_t>(out, seg.face_cluster[f]);
  }
  return out;
}

}  // namespace coverpath
