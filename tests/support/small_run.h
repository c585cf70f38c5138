#pragma once
// A small ball run through the stages before the robot: the robot tests'
// common input.

#include "coverpath/robot/trajectory.h"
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

// The configurations of one move at most `step_rad` apart on every joint:
// a straight move by its joints, a blended stretch in time at `fastest_rad_s`
// (the quickest joint's speed limit). Both ends included.
std::vector<Joints> dense_configurations(const std::vector<TimedMove>& moves, const TimedMove& move, double step_rad,
                                         double fastest_rad_s);

}  // namespace coverpath::test
