#include "coverpath/metrics/table1.h"

#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/metrics/baseline.h"
#include "coverpath/segment/ccvt.h"

#include <chrono>
#include <cstdio>
#include <map>

namespace coverpath {
namespace {

constexpr const char* kMethods[] = {"bl", "bl3", "l1", "l2", "l1n", "l2n"};  // the paper's column order, widened

std::string cell(const std::optional<double>& v) {
  if (!v) return "–";
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", *v);
  return text;
}

}  // namespace

std::vector<Table1Row> table1_rows(const LoadedMesh& loaded, const Table1Options& options) {
  const TriMesh& mesh = loaded.mesh;
  const std::string name = loaded.path.filename().string();
  std::vector<Table1Row> rows;
  std::int64_t ours = 0;
  for (const CcvtMetric metric : {CcvtMetric::kL1, CcvtMetric::kL2, CcvtMetric::kL1n, CcvtMetric::kL2n}) {
    const auto start = std::chrono::steady_clock::now();
    CcvtOptions o;  // the paper's parameters are the defaults
    o.metric = metric;
    o.nozzle_radius_m = options.nozzle_radius_m;
    o.seed = options.seed;
    const Segmentation seg = segment_ccvt(mesh, o);
    const ClusterGeodesics g = cluster_geodesics(mesh, seg, {.exact_radius_m = options.nozzle_radius_m});
    const auto counts = coverage_counts(mesh.num_faces(), g.patch_faces, g.patch_distances, options.nozzle_radius_m);
    Table1Row row;
    row.mesh = name;
    row.method = to_string(metric);
    row.coverage = coverage_metrics(mesh, counts, static_cast<std::int64_t>(seg.clusters.size()));
    row.rsd_pct = seg.metrics.rsd_pct;
    row.f_unreach_pct = seg.metrics.f_unreach_pct;
    row.area_sd_m2 = seg.metrics.area_sd_m2;
    row.energy_history = seg.energy_history;
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (metric == CcvtMetric::kL1n) ours = row.coverage.viewpoints;
    rows.push_back(std::move(row));
  }
  for (const int times : {1, 3}) {
    const Baseline b = random_viewpoint_baseline(
        mesh, {.viewpoints = static_cast<std::int32_t>(times * ours), .radius_m = options.nozzle_radius_m, .seed = options.seed});
    Table1Row row;
    row.mesh = name;
    row.method = times == 1 ? "bl" : "bl3";
    row.coverage = b.coverage;
    row.rsd_pct = b.clusters.rsd_pct;
    row.f_unreach_pct = b.clusters.f_unreach_pct;
    row.area_sd_m2 = b.clusters.area_sd_m2;
    row.seconds = b.seconds;
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string table1_markdown(const std::vector<Table1Row>& rows) {
  std::map<std::string, std::map<std::string, const Table1Row*>> by_mesh;
  std::vector<std::string> meshes;
  for (const Table1Row& r : rows) {
    if (!by_mesh.contains(r.mesh)) meshes.push_back(r.mesh);
    by_mesh[r.mesh][r.method] = &r;
  }
  std::string out = "# Table I (coverpath)\n\nCoverage, overlap, RSD and F_unreach in %, per method "
                    "(bl, bl3: random viewpoints + greedy set cover with as many / three times as many viewpoints "
                    "as l1n; l1n is the paper's method). Definitions: docs/metrics.md.\n\n| mesh |";
  for (const char* criterion : {"Coverage", "Overlap", "RSD", "F_unreach"})
    for (const char* m : kMethods) out += std::string(" ") + criterion + " " + m + " |";
  out += "\n|---|";
  for (int k = 0; k < 24; ++k) out += "---|";
  out += "\n";
  for (const std::string& mesh : meshes) {
    out += "| " + mesh + " |";
    auto& methods = by_mesh[mesh];
    auto value = [&](const char* m, auto get) {
      const auto it = methods.find(m);
      return it == methods.end() ? std::string("–") : cell(get(*it->second));
    };
    for (const char* m : kMethods) out += " " + value(m, [](const Table1Row& r) { return std::optional<double>(r.coverage.coverage_pct); }) + " |";
    for (const char* m : kMethods) out += " " + value(m, [](const Table1Row& r) { return std::optional<double>(r.coverage.overlap_pct); }) + " |";
    for (const char* m : kMethods) out += " " + value(m, [](const Table1Row& r) { return r.rsd_pct; }) + " |";
    for (const char* m : kMethods) out += " " + value(m, [](const Table1Row& r) { return r.f_unreach_pct; }) + " |";
    out += "\n";
  }
  return out;
}

Json table1_json(const std::vector<Table1Row>& rows, const Table1Options& options) {
  Json j;
  j["parameters"] = {{"nozzle_radius_m", options.nozzle_radius_m}, {"seed", options.seed}, {"alpha2", 0.93},
                     {"alpha3", 1.0 / 1.9}, {"alpha4", 7.0}, {"num_clusters", "area / (pi r_c^2)"}};
  Json list = Json::array();
  for (const Table1Row& r : rows) {
    Json e = {{"mesh", r.mesh},
              {"method", r.method},
              {"viewpoints", r.coverage.viewpoints},
              {"coverage_pct", r.coverage.coverage_pct},
              {"overlap_pct", r.coverage.overlap_pct},
              {"coverage_faces_pct", r.coverage.coverage_faces_pct},
              {"overlap_faces_pct", r.coverage.overlap_faces_pct},
              {"seconds", r.seconds}};
    if (r.rsd_pct) {
      e["rsd_pct"] = *r.rsd_pct;
      e["f_unreach_pct"] = *r.f_unreach_pct;
      e["area_sd_m2"] = *r.area_sd_m2;  // Fig. 3
    }
    if (!r.energy_history.empty()) e["energy_history"] = r.energy_history;  // Fig. 4
    list.push_back(std::move(e));
  }
  j["rows"] = std::move(list);
  return j;
}

std::string coverage_target_markdown(const std::vector<CoverageTargetRow>& rows) {
  std::string out = "\n## Beyond Table I: the coverage target\n\nViewpoints from the segmentation + fill-in, and "
                    "over the hexagonal covering's bound; coverage and overlap of every aim point (geodesic r_c); "
                    "planned: blown by the planned viewpoints (r_c, θ0, a clear jet), alone and with the unblowable "
                    "area; delivered: by the robot's program (with --delivered). In %.\n\n"
                    "| mesh | method | target | viewpoints | / bound | coverage | overlap | planned | planned + "
                    "unblowable | unblowable | delivered | F_unreach | time (s) |\n"
                    "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const CoverageTargetRow& r : rows) {
    char line[512];
    std::snprintf(line, sizeof line, "| %s | %s | %.1f | %lld + %lld | %.2f | %s | %s | %s | %s | %s | %s | %s | %.1f |\n",
                  r.mesh.c_str(), r.method.c_str(), r.target_pct, static_cast<long long>(r.segmented),
                  static_cast<long long>(r.fill_in),
                  r.covering_bound > 0 ? double(r.segmented + r.fill_in) / r.covering_bound : 0.0,
                  cell(r.coverage_pct).c_str(), cell(r.planned_overlap_pct).c_str(), cell(r.planned_pct).c_str(),
                  cell(r.planned_or_unblowable_pct).c_str(), cell(r.unblowable_pct).c_str(),
                  cell(r.delivered_pct).c_str(), cell(r.f_unreach_pct).c_str(), r.seconds);
    out += line;
  }
  return out;
}

Json coverage_target_json(const std::vector<CoverageTargetRow>& rows) {
  Json list = Json::array();
  for (const CoverageTargetRow& r : rows) {
    Json e = {{"mesh", r.mesh},
              {"method", r.method},
              {"target_pct", r.target_pct},
              {"segmented_viewpoints", r.segmented},
              {"fill_in_viewpoints", r.fill_in},
              {"covering_bound_viewpoints", r.covering_bound},
              {"coverage_pct", r.coverage_pct},
              {"overlap_pct", r.overlap_pct},
              {"planned_coverage_pct", r.planned_pct},
              {"planned_overlap_pct", r.planned_overlap_pct},
              {"planned_or_unblowable_pct", r.planned_or_unblowable_pct},
              {"unblowable_pct", r.unblowable_pct},
              {"f_unreach_pct", r.f_unreach_pct},
              {"seconds", r.seconds}};
    e["delivered_coverage_pct"] = r.delivered_pct ? Json(*r.delivered_pct) : Json(nullptr);
    list.push_back(std::move(e));
  }
  return list;
}

}  // namespace coverpath
