#include "coverpath/metrics/coverage.h"

#include "coverpath/core/exceptions.h"

#include <string>

namespace coverpath {

std::vector<std::int32_t> coverage_counts(std::int32_t num_faces, std::span<const std::vector<std::int32_t>> faces,
                                          std::span<const std::vector<float>> distances, double radius_m) {
  if (faces.size() != distances.size()) {
    throw Error(ErrorKind::kInternal, "coverage: " + std::to_string(faces.size()) + " face lists but " +
                                          std::to_string(distances.size()) + " distance lists");
  }
  std::vector<std::int32_t> counts(static_cast<std::size_t>(num_faces), 0);
  // Which generator counted each face last: a face listed twice by one
  // generator would pass for overlap, so it is refused as a bug upstream.
  std::vector<std::int64_t> counted_by(static_cast<std::size_t>(num_faces), -1);
  for (std::size_t i = 0; i < faces.size(); ++i) {
    if (faces[i].size() != distances[i].size()) {
      throw Error(ErrorKind::kInternal, "coverage: generator " + std::to_string(i) + " lists " +
                                            std::to_string(faces[i].size()) + " faces but " +
                                            std::to_string(distances[i].size()) + " distances");
    }
    for (std::size_t k = 0; k < faces[i].size(); ++k) {
      const std::int32_t f = faces[i][k];
      if (f < 0 || f >= num_faces || counted_by[f] == static_cast<std::int64_t>(i)) {
        throw Error(ErrorKind::kInternal, "coverage: generator " + std::to_string(i) + " lists face " +
                                              std::to_string(f) + (f < 0 || f >= num_faces ? " (out of range)" : " twice"));
      }
      counted_by[f] = static_cast<std::int64_t>(i);
      const float d = distances[i][k];
      if (d >= 0.0f && d <= radius_m) ++counts[static_cast<std::size_t>(f)];
    }
  }
  return counts;
}

CoverageMetrics coverage_metrics(const TriMesh& mesh, std::span<const std::int32_t> counts, std::int64_t viewpoints) {
  CoverageMetrics m;
  m.viewpoints = viewpoints;
  const std::int32_t n = mesh.num_faces();
  if (counts.size() != static_cast<std::size_t>(n)) {
    throw Error(ErrorKind::kInternal, "coverage: " + std::to_string(counts.size()) + " counts for " +
                                          std::to_string(n) + " faces");
  }
  if (n == 0) return m;
  // One pass in face order sums the covered, the overlapped and the whole
  // area alike: with rounding monotone in each addend, a subset's sum can
  // never exceed the whole's, so any share above 100 % (or an overlap above
  // the coverage) is an over-count, never rounding, and is reported as a bug.
  double covered = 0.0, overlapped = 0.0, area = 0.0;
  std::int64_t covered_faces = 0, overlapped_faces = 0;
  for (std::int32_t f = 0; f < n; ++f) {
    const double a = mesh.face_areas()(f);
    area += a;
    if (counts[f] >= 1) covered += a, ++covered_faces;
    if (counts[f] >= 2) overlapped += a, ++overlapped_faces;
  }
  m.coverage_pct = area > 0 ? 100.0 * covered / area : 0.0;
  m.overlap_pct = area > 0 ? 100.0 * overlapped / area : 0.0;
  m.coverage_faces_pct = 100.0 * static_cast<double>(covered_faces) / n;
  m.overlap_faces_pct = 100.0 * static_cast<double>(overlapped_faces) / n;
  if (!(m.coverage_pct <= 100.0) || !(m.overlap_pct <= m.coverage_pct) || m.coverage_faces_pct > 100.0 ||
      m.overlap_faces_pct > m.coverage_faces_pct) {
    throw Error(ErrorKind::kInternal, "coverage: over-count (coverage " + std::to_string(m.coverage_pct) +
                                          " %, overlap " + std::to_string(m.overlap_pct) + " %)");
  }
  return m;
}

}  // namespace coverpath
