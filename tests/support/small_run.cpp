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

}  // namespace coverpath::test
