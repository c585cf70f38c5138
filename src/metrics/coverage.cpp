#include "coverpath/metrics/coverage.h"

#include "coverpath/core/exceptions.h"

#include <algorithm>
#include <string>

namespace coverpath {

std::vector<std::int32_t> coverage_counts(std::int32_t num_faces, std::span<const std::vector<std::int32_t>> faces,
                                          std::span<const std::vector<float>> distances, double radius_m) {
  if (faces.size() != distances.size()) {
    throw Error(ErrorKind::kInternal, "coverage: " + std::to_string(faces.size()) + " face lists but " +
                                          std::to_string(distances.size()) + " distance lists");
  }
  std::vector<std::int32_t> counts(static_cast<std::size_t>(num_faces), 0);
  for (std::size_t i = 0; i < faces.size(); ++i) {
    for (std::size_t k = 0; k < faces[i].size(); ++k) {
      const float d = distances[i][k];
      if (d >= 0.0f && d <= radius_m) ++counts[static_cast<std::size_t>(faces[i][k])];
    }
  }
  return counts;
}

CoverageMetrics coverage_metrics(const TriMesh& mesh, std::span<const std::int32_t> counts, std::int64_t viewpoints) {
  CoverageMetrics m;
  m.viewpoints = viewpoints;
  const std::int32_t n = mesh.num_faces();
  if (n == 0) return m;
  double covered = 0.0, overlapped = 0.0;
  std::int64_t covered_faces = 0, overlapped_faces = 0;
  for (std::int32_t f = 0; f < n; ++f) {
    const double a = mesh.face_areas()(f);
    if (counts[f] >= 1) covered += a, ++covered_faces;
    if (counts[f] >= 2) overlapped += a, ++overlapped_faces;
  }
  const double area = mesh.total_area();
  // Summed face areas may exceed the total by rounding: never report > 100 %.
  m.coverage_pct = area > 0 ? std::min(100.0, 100.0 * covered / area) : 0.0;
  m.overlap_pct = area > 0 ? std::min(m.coverage_pct, 100.0 * overlapped / area) : 0.0;
  m.coverage_faces_pct = 100.0 * static_cast<double>(covered_faces) / n;
  m.overlap_faces_pct = 100.0 * static_cast<double>(overlapped_faces) / n;
  return m;
}

}  // namespace coverpath
