#pragma once
// A small ball run through the stages before the robot: the robot tests'
// common input.

#include "coverpath/segment/ccvt.h"
#include "coverpath/tour/coverage_tour.h"
#include "coverpath/view/viewpoints.h"

namespace coverpath::test {

struct SmallRun {
  TriMesh part;
  Segmentation seg;
  ViewResult view;
  CoverageTour tour;
};

// An icosphere of this radius (metres), `clusters` CCVT clusters, their
// viewpoints and the geodesic tour.
SmallRun small_run(double radius, int clusters);

}  // namespace coverpath::test
