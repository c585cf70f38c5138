#include "small_run.h"

#include "coverpath/geodesic/cluster_geodesics.h"
#include "fixtures.h"

namespace coverpath::test {

SmallRun small_run(double radius, int clusters) {
  SmallRun r;
  r.part = make_icosphere(3, radius);
  r.seg = segment_ccvt(r.part, {.num_clusters = clusters});
  r.view = plan_viewpoints(r.part, r.seg);
  r.tour = coverage_tour(r.part, r.seg, cluster_geodesics(r.part, r.seg));
  return r;
}

std::vector<Joints> dense_configurations(const std::vector<TimedMove>& moves, const TimedMove& m, double step_rad,
                                         double fastest_rad_s) {
  const double span = m.path ? m.duration_s * fastest_rad_s : (m.to - m.from).cwiseAbs().maxCoeff();
  const int steps = std::max(1, static_cast<int>(std::ceil(span / step_rad)));
  std::vector<Joints> out;
  out.reserve(static_cast<std::size_t>(steps) + 1);
  for (int k = 0; k <= steps; ++k) {
    const double f = static_cast<double>(k) / steps;
    out.push_back(m.path ? sample(moves, m.start_s + f * m.duration_s).position : Joints(m.from + (m.to - m.from) * f));
  }
  return out;
}

}  // namespace coverpath::test
