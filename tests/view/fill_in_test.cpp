// Complete coverage (issue 12): the coverage target, fill-in viewpoints and
// the shape-respecting segmentation, checked against the covering bound and
// against an independent whole-mesh geodesic.
#include "coverpath/view/fill_in.h"

#include "coverpath/geodesic/cgal_geodesic.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/geodesic/exact_geodesic.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/pipeline.h"
#include "support/fixtures.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace coverpath {
namespace {

namespace fs = std::filesystem;

const double kCovering = 2.0 * M_PI / (3.0 * std::sqrt(3.0));  // discs per disc area, hexagonal covering

PlanResult view_plan(const TriMesh& mesh, const std::string& name, PlanOptions options = {}) {
  static test::TempDir dir;
  const fs::path path = dir / (name + ".stl");  // the reader welds coincident corners
  test::write_stl_binary(path, mesh);
  options.read.units = Units::kMetres;
  options.stages = {Stage::kMesh, Stage::kSegment, Stage::kView};
  return run_plan(path, options);
}

double covering_bound(const TriMesh& mesh, double r_c) { return kCovering * mesh.total_area() / (M_PI * r_c * r_c); }

// The default reaches the target, and with few viewpoints: within 15 % of
// the hexagonal covering's count, on a plane and on a sphere.
void expect_near_the_covering_bound(const TriMesh& mesh, const std::string& name, double within) {
  const PlanResult r = view_plan(mesh, name);
  ASSERT_TRUE(r.fill_in.has_value());
  const double done = planned_or_unblowable_pct(r);
  EXPECT_GE(done, 99.5) << name;
  const double bound = covering_bound(mesh, CcvtOptions{}.nozzle_radius_m);
  const auto viewpoints = static_cast<double>(r.view->viewpoints.size());
  std::printf("[fill-in] %s: %.0f viewpoints (%d segmented + %zu fill-in), covering bound %.0f, ratio %.3f; planned "
              "%.2f %%, overlap %.1f %%\n",
              name.c_str(), viewpoints, r.ccvt_clusters, r.fill_in->shots.size(), bound, viewpoints / bound,
              r.planned_coverage->coverage_pct, r.planned_coverage->overlap_pct);
  EXPECT_LE(viewpoints, within * bound) << name;
  EXPECT_GE(viewpoints, bound * 0.999) << name << ": fewer discs than the covering bound cannot cover";
}

TEST(FillIn, FlatSquareReachesTheTargetNearTheCoveringBound) {
  // 30 cm a side: the boundary's share of the discs stays small. Within 15 %
  // of the bound (issue 12): 1.088 with the aims moved into the gaps, 1.166
  // without.
  expect_near_the_covering_bound(test::make_rect_grid(160, 160, 0.3, 0.3), "square", 1.15);
}

TEST(FillIn, SphereReachesTheTargetNearTheCoveringBound) {
  expect_near_the_covering_bound(test::make_icosphere(5, 0.05), "sphere", 1.15);
}

// The sharp-edge rule: on a cube each segmented cluster lies on one side, and
// every face of all six sides is blown as planned.
TEST(FillIn, CubeClustersKeepToOneSideAndEveryFaceIsBlown) {
  // A 6 cm cube, each side a 24 x 24 grid (the fixture's cube has 2 triangles
  // a side), written as STL so that the reader welds the sides' edges.
  TriMesh cube;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double side : {-1.0, 1.0}) {
      const TriMesh grid = test::make_rect_grid(24, 24, 0.06, 0.06);
      Vertices v = grid.vertices().rowwise() - Eigen::RowVector3d(0.03, 0.03, 0.0);
      v.col(2).setConstant(side * 0.03);
      Faces f = grid.faces();
      if (side < 0) f.col(1).swap(f.col(2));  // facing -z
      // z -> axis, cyclically, so the orientation is kept.
      Vertices turned(v.rows(), 3);
      turned.col(axis) = v.col(2);
      turned.col((axis + 1) % 3) = v.col(0);
      turned.col((axis + 2) % 3) = v.col(1);
      turned = (turned * 1e6).array().round() / 1e6;  // the shared edges, bit for bit
      cube = cube.num_faces() == 0 ? TriMesh(turned, f) : test::concatenate(cube, TriMesh(turned, f));
    }
  }
  PlanOptions complete;
  complete.coverage_target_pct = 100.0;
  const PlanResult r = view_plan(cube, "cube", complete);
  ASSERT_TRUE(r.segmentation.has_value());
  const TriMesh& mesh = r.input.mesh;
  ASSERT_TRUE(r.input.report.closed) << "the sides must be welded";
  // Every face's normal is one of the six axes; clusters from the CCVT hold one.
  std::vector<Eigen::Vector3d> normal_of(r.segmentation->clusters.size(), Eigen::Vector3d::Zero());
  std::vector<int> sides(r.segmentation->clusters.size(), 0);
  for (std::int32_t f = 0; f < mesh.num_faces(); ++f) {
    const auto c = static_cast<std::size_t>(r.segmentation->face_cluster[f]);
    if (r.segmentation->clusters[c].fill_in) continue;
    if (sides[c] == 0) {
      normal_of[c] = mesh.normal(f);
      sides[c] = 1;
    } else if (mesh.normal(f).dot(normal_of[c]) < 0.99) {
      sides[c] = 2;
    }
  }
  for (std::size_t c = 0; c < sides.size(); ++c) EXPECT_LE(sides[c], 1) << "cluster " << c << " straddles an edge";
  std::int64_t unblown = 0;
  for (const std::int32_t n : r.planned_counts) unblown += n == 0;
  EXPECT_EQ(unblown, 0) << "of " << mesh.num_faces() << " faces";
  EXPECT_EQ(planned_or_unblowable_pct(r), 100.0);

  // The paper's segmentation does straddle the cube's edges.
  PlanOptions paper;
  use_paper_method(paper);
  const PlanResult p = view_plan(cube, "cube-paper", paper);
  EXPECT_GT(p.segmentation->metrics.f_unreach_pct, 0.0);
  EXPECT_FALSE(p.fill_in.has_value());
  EXPECT_LT(p.planned_coverage->coverage_pct, 99.5);
}

// Every face counted as blown really is within r_c of a blowing shot's aim
// point: checked on sampled faces with CGAL on the whole mesh, not the disc's
// grown patch.
TEST(FillIn, BlownFacesAreWithinTheRadiusOnTheWholeMesh) {
  const TriMesh sphere = test::make_icosphere(3, 0.03);
  const PlanResult r = view_plan(sphere, "small-sphere");
  const TriMesh& mesh = r.input.mesh;
  const double r_c = CcvtOptions{}.nozzle_radius_m;
  ASSERT_TRUE(r.discs.has_value());
  std::mt19937_64 rng(12);
  std::uniform_int_distribution<std::int32_t> pick(0, mesh.num_faces() - 1);
  CgalGeodesic whole(mesh);
  int checked = 0;
  for (int trial = 0; trial < 400 && checked < 60; ++trial) {
    const std::int32_t f = pick(rng);
    if (r.planned_counts[f] == 0) continue;
    // The nearest aim point on the whole mesh is within r_c.
    double nearest = 1e300;
    for (const Cluster& c : r.segmentation->clusters) {
      if ((c.generator - mesh.centroid(f)).norm() > 2 * r_c) continue;
      whole.set_source({c.generator_face, c.generator_barycentric});
      const auto d = whole.distance({f, Eigen::Vector3d::Constant(1.0 / 3.0)});
      if (d) nearest = std::min(nearest, *d);
    }
    EXPECT_LE(nearest, r_c + 1e-9) << "face " << f;
    ++checked;
  }
  EXPECT_GE(checked, 60);
  // The fill-in clusters' discs are the fill-in's own, as measured afresh.
  int fill_ins = 0;
  for (std::size_t c = 0; c < r.segmentation->clusters.size(); ++c) {
    const Cluster& cl = r.segmentation->clusters[c];
    if (!cl.fill_in) continue;
    const GeodesicDisc disc = geodesic_disc(mesh, {cl.generator_face, cl.generator_barycentric}, r_c);
    EXPECT_EQ(disc.faces, r.discs->faces[c]);
    EXPECT_EQ(disc.distances, r.discs->distances[c]);
    ++fill_ins;
  }
  EXPECT_GT(fill_ins, 0);
  // And each disc's distances agree with the whole mesh's.
  for (std::size_t c = 0; c < r.segmentation->clusters.size(); c += 17) {
    const Cluster& cl = r.segmentation->clusters[c];
    whole.set_source({cl.generator_face, cl.generator_barycentric});
    for (std::size_t k = 0; k < r.discs->faces[c].size(); k += 5) {
      const std::int32_t f = r.discs->faces[c][k];
      EXPECT_NEAR(*whole.distance({f, Eigen::Vector3d::Constant(1.0 / 3.0)}), r.discs->distances[c][k], 1e-6);
    }
  }
}

// Fill-in on its own: what it claims to blow meets the three conditions, and
// it reaches the target on a plane where nothing was blown.
TEST(FillIn, ShotsBlowWhatTheyClaimAndReachTheTarget) {
  const TriMesh plane = test::make_rect_grid(60, 60, 0.08, 0.08);
  const RayCaster caster(plane);
  const CandidateRays rays = candidate_rays();
  const std::vector<std::uint8_t> none(static_cast<std::size_t>(plane.num_faces()), 0);
  FillInOptions options;
  const FillInResult r = choose_fill_in(plane, caster, rays, none, {}, {}, options);
  EXPECT_TRUE(r.reached);
  EXPECT_GE(r.after_pct, 99.5);
  EXPECT_EQ(r.before_pct, 0.0);
  std::vector<int> blown(static_cast<std::size_t>(plane.num_faces()), 0);
  for (const FillInShot& s : r.shots) {
    const auto disc = faces_within(plane, s.aim, options.radius_m);
    EXPECT_TRUE(std::is_sorted(s.faces.begin(), s.faces.end()));
    for (const std::int32_t f : s.faces) {
      EXPECT_TRUE(std::binary_search(disc.begin(), disc.end(), f));
      EXPECT_GE(plane.normal(f).dot(s.ray), std::cos(options.max_angle_rad) - 1e-12);
    }
    for (const std::int32_t f : s.new_faces) {
      EXPECT_EQ(blown[f], 0) << "a face is new to one shot only";
      blown[f] = 1;
    }
  }
  // The kept shots (after dropping redundant ones) still reach the target, and
  // each new face list is what no earlier kept shot blew.
  double area = 0.0;
  for (std::int32_t f = 0; f < plane.num_faces(); ++f) area += blown[f] ? plane.face_areas()(f) : 0.0;
  EXPECT_GE(100.0 * area / plane.total_area(), options.target_pct);
  EXPECT_NEAR(100.0 * area / plane.total_area(), r.after_pct, 1e-9);
  // A target of 0 needs nothing; one past 100 is refused.
  EXPECT_TRUE(choose_fill_in(plane, caster, rays, none, {}, {}, {.target_pct = 0.0}).shots.empty());
  EXPECT_THROW(choose_fill_in(plane, caster, rays, none, {}, {}, {.target_pct = 100.5}), OptionError);
  // What is already blown is not blown again.
  std::vector<std::uint8_t> all(none.size(), 1);
  const FillInResult nothing = choose_fill_in(plane, caster, rays, all, {}, {}, options);
  EXPECT_TRUE(nothing.shots.empty());
  EXPECT_NEAR(nothing.before_pct, 100.0, 1e-9);
}

TEST(SmoothRegions, CubeSidesSphereAndTheSmallRegionRule) {
  const TriMesh cube = test::make_cube(0.04);
  std::int32_t n = 0;
  const auto sides = smooth_regions(cube, M_PI / 3, 0.0, &n);
  EXPECT_EQ(n, 6);
  for (std::int32_t f = 0; f < cube.num_faces(); ++f) {
    for (std::int32_t g = 0; g < cube.num_faces(); ++g) {
      EXPECT_EQ(sides[f] == sides[g], cube.normal(f).dot(cube.normal(g)) > 0.99);
    }
  }
  smooth_regions(test::make_icosphere(3, 0.05), M_PI / 3, 0.0, &n);
  EXPECT_EQ(n, 1);
  // Sides of 16 cm² each, and a smallest region of 20 cm²: they merge, into one.
  smooth_regions(cube, M_PI / 3, 20e-4, &n);
  EXPECT_EQ(n, 1);
  // 10 cm²: each side is already large enough.
  smooth_regions(cube, M_PI / 3, 10e-4, &n);
  EXPECT_EQ(n, 6);
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

// core/nozzle.h: one nozzle for every stage. Set on PlanOptions, it sizes the
// segmentation, the view and coverage alike; a stage field set apart from it
// is refused rather than silently overridden.
TEST(Nozzle, OneNozzleSizesEveryStage) {
  const TriMesh ball = test::make_icosphere(3, 0.04);
  PlanOptions options;
  options.nozzle.radius_m = 0.01;
  options.nozzle.standoff_m = 0.06;
  const PlanResult r = view_plan(ball, "nozzle", options);
  const Nozzle& n = options.nozzle;
  EXPECT_DOUBLE_EQ(n.footprint_m2(), M_PI * 1e-4);
  EXPECT_DOUBLE_EQ(r.segmentation->metrics.sigma_e_m2, n.footprint_m2());
  EXPECT_EQ(r.ccvt_clusters, clusters_for_nozzle(kShapeClustersPerDisc * r.input.mesh.total_area(), n.radius_m));
  for (const Viewpoint& v : r.view->viewpoints) EXPECT_NEAR((v.position - v.surface_point).norm(), 0.06, 1e-12);
  for (std::size_t c = 0; c < r.discs->distances.size(); ++c) {
    for (const float d : r.discs->distances[c]) EXPECT_LE(d, n.radius_m * (1 + 1e-6));
  }
  EXPECT_NEAR(n.covering_bound(1.0), 2.0 * M_PI / (3.0 * std::sqrt(3.0)) / (M_PI * 1e-4), 1e-9);

  PlanOptions apart;
  apart.segment.nozzle_radius_m = 0.01;  // the old way: would have disagreed with the view's r_c
  EXPECT_THROW(view_plan(ball, "apart", apart), OptionError);
  PlanOptions flat;
  flat.nozzle.max_angle_rad = M_PI / 2;
  EXPECT_THROW(view_plan(ball, "flat", flat), OptionError);
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

// Aims near the gaps, not only in them, on a plane half blown already: more
// candidates, some shots aimed at a blown face, and the target still met.
// (Greedy set cover is not monotone in its candidates: more of them can take
// more shots, so the option is off by default.)
TEST(FillIn, AimsNearTheGapsAreUsed) {
  const TriMesh plane = test::make_rect_grid(60, 60, 0.08, 0.08);
  const RayCaster caster(plane);
  const CandidateRays rays = candidate_rays();
  // Blown: a checkerboard of 1 cm squares, so the gaps are many and apart.
  std::vector<std::uint8_t> blown(static_cast<std::size_t>(plane.num_faces()), 0);
  for (std::int32_t f = 0; f < plane.num_faces(); ++f) {
    const Eigen::Vector3d c = plane.centroid(f);
    blown[f] = (static_cast<int>(c.x() / 0.01) + static_cast<int>(c.y() / 0.01)) % 2 == 0;
  }
  const FillInResult in_gaps = choose_fill_in(plane, caster, rays, blown, {}, {}, {});
  const FillInResult near = choose_fill_in(plane, caster, rays, blown, {}, {}, {.aim_reach_rel = 0.5});
  EXPECT_TRUE(in_gaps.reached);
  EXPECT_TRUE(near.reached);
  EXPECT_GT(near.candidates, in_gaps.candidates);
  // Redundant shots dropped: what the kept ones blow still reaches the target.
  for (const FillInResult* result : {&in_gaps, &near}) {
    std::vector<std::uint8_t> done = blown;
    for (const FillInShot& shot : result->shots) {
      for (const std::int32_t f : shot.faces) done[f] = 1;
    }
    double area = 0.0;
    for (std::int32_t f = 0; f < plane.num_faces(); ++f) area += done[f] ? plane.face_areas()(f) : 0.0;
    EXPECT_GE(100.0 * area / plane.total_area(), 99.5);
  }
  std::printf("[fill-in] checkerboard: %lld and %lld shots dropped as redundant\n",
              static_cast<long long>(in_gaps.pruned), static_cast<long long>(near.pruned));
  std::size_t on_blown = 0;
  for (const FillInShot& shot : near.shots) on_blown += blown[shot.aim.face];
  EXPECT_GT(on_blown, 0u);
  for (const FillInShot& shot : in_gaps.shots) EXPECT_EQ(blown[shot.aim.face], 0);
  std::printf("[fill-in] checkerboard: %zu shots aiming in the gaps, %zu aiming near them\n", in_gaps.shots.size(),
              near.shots.size());
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

// On a printed part greedy picks shots that later ones make redundant; they
// are dropped, and the target still holds, measured again by the pipeline.
TEST(FillIn, RedundantShotsAreDroppedOnAPrintedPart) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  PlanOptions options;
  options.stages = {Stage::kMesh, Stage::kSegment, Stage::kView};
  const PlanResult r = run_plan(dir / "prusa_spool_holder.stl", options);
  ASSERT_TRUE(r.fill_in.has_value());
  EXPECT_GT(r.fill_in->pruned, 0);
  EXPECT_GE(planned_or_unblowable_pct(r), options.coverage_target_pct);
  std::printf("[fill-in] spool holder: %zu fill-in shots kept, %lld dropped as redundant\n", r.fill_in->shots.size(),
              static_cast<long long>(r.fill_in->pruned));
}

// The walls of a blind hole 1 cm wide and 8 cm deep: no jet within 60° of
// their normals is clear at the 5 cm standoff, but one tilted into the hole
// is at about a centimetre. With a shortest standoff of 5 mm the fill-in
// blows them from closer, with the footprint shrunk to match, and the plan
// reads back from its segmentation.json to the same viewpoints.
TEST(FillIn, ShotsCloserThanTheStandoffBlowTheWallsOfANarrowHole) {
  test::TempDir dir;
  test::write_stl_binary(dir / "hole.stl", test::make_deep_hole());
  PlanOptions options;
  options.read.units = Units::kMetres;
  options.stages = {Stage::kMesh, Stage::kSegment, Stage::kView};
  options.nozzle.radius_m = options.segment.nozzle_radius_m = 0.05;  // so that a shot's disc holds a wall face
  options.nozzle.min_standoff_m = options.nozzle.standoff_m;          // one standoff: the walls are lost
  const PlanResult far = run_plan(dir / "hole.stl", options);
  EXPECT_GT(unblowable_share(far).coverage_faces_pct, 75.0);
  options.nozzle.min_standoff_m = 0.005;
  const PlanResult near = run_plan(dir / "hole.stl", options);
  EXPECT_EQ(unblowable_share(near).coverage_pct, 0.0);
  EXPECT_GE(planned_or_unblowable_pct(near), options.coverage_target_pct);
  std::int32_t closer = 0;
  for (const Cluster& c : near.segmentation->clusters) {
    if (c.standoff_m == 0.0) continue;
    ++closer;
    EXPECT_TRUE(c.fill_in);
    EXPECT_LT(c.standoff_m, options.nozzle.standoff_m);
    EXPECT_GE(c.standoff_m, options.nozzle.min_standoff_m);
    const Viewpoint& v = near.view->viewpoints[static_cast<std::size_t>(c.id)];
    EXPECT_NEAR((v.position - v.surface_point).norm(), c.standoff_m, 1e-12);
    // Its disc is the footprint at that standoff.
    for (const float d : near.discs->distances[static_cast<std::size_t>(c.id)]) {
      EXPECT_LE(d, options.nozzle.radius_at(c.standoff_m) + 1e-7);
    }
  }
  EXPECT_GE(closer, 1);
  prepare_output_dir(dir / "out", false);
  write_plan_artifacts(near, options, dir / "out");
  PlanOptions again = options;
  again.segmentation_file = dir / "out" / "segmentation.json";
  const PlanResult back = run_plan(dir / "hole.stl", again);
  ASSERT_EQ(back.view->viewpoints.size(), near.view->viewpoints.size());
  for (std::size_t k = 0; k < back.view->viewpoints.size(); ++k) {
    EXPECT_LT((back.view->viewpoints[k].position - near.view->viewpoints[k].position).norm(), 1e-9) << k;
  }
  EXPECT_EQ(back.planned_counts, near.planned_counts);
}

// Moving the clusters' aims into the gaps: the blown share never falls, it
// rises on a plan with gaps, every moved generator sits on a face of its own
// cluster with its exact disc, and the counts match a fresh measurement.
TEST(FillIn, AimsMovedIntoTheGapsBlowMoreAndStayConsistent) {
  test::TempDir dir;
  test::write_stl_binary(dir / "plate.stl", test::make_rect_grid(60, 60, 0.12, 0.12));
  PlanOptions options;
  options.read.units = Units::kMetres;
  options.stages = {Stage::kMesh, Stage::kSegment, Stage::kView};
  options.coverage_target_pct = 0.0;  // the clusters' own shots, gaps and all
  const PlanResult r = run_plan(dir / "plate.stl", options);
  const TriMesh& mesh = r.input.mesh;
  Segmentation seg = *r.segmentation;
  GeodesicDiscs discs = *r.discs;
  const RayCaster caster(mesh);
  FillInOptions fill;
  fill.offset_m = 1e-6 * mesh.diagonal();
  const AimMoves moves = move_aims_into_gaps(mesh, caster, seg, r.view->viewpoints, discs, {}, fill);
  std::printf("[fill-in] plate: %d gaps, %d moves in %d passes, %.2f -> %.2f %%\n", moves.gaps, moves.moved,
              moves.passes, moves.before_pct, moves.after_pct);
  EXPECT_NEAR(moves.before_pct, r.planned_coverage->coverage_pct, 1e-6);
  EXPECT_GT(moves.gaps, 5);
  EXPECT_GT(moves.moved, 0);
  EXPECT_GT(moves.after_pct, moves.before_pct + 0.1);  // a seventh of the gaps closed
  for (const Cluster& c : seg.clusters) {
    EXPECT_EQ(seg.face_cluster[c.generator_face], c.id);
    const Cluster& was = r.segmentation->clusters[static_cast<std::size_t>(c.id)];
    if (c.generator_face == was.generator_face) continue;
    const GeodesicDisc exact = geodesic_disc(mesh, {c.generator_face, c.generator_barycentric}, fill.radius_m);
    EXPECT_EQ(discs.faces[static_cast<std::size_t>(c.id)], exact.faces);
  }
  // The view stage on the moved clusters blows what the moves counted.
  ViewOptions view;
  const ViewResult after = plan_viewpoints(mesh, seg, view);
  std::vector<Shot> shots;
  for (const Viewpoint& v : after.viewpoints) shots.push_back({v.cluster, v.position, v.direction});
  const DeliveryOptions delivery{.radius_m = fill.radius_m, .offset_m = fill.offset_m};
  const auto counts = delivered_counts(mesh, caster, discs.faces, discs.distances, shots, delivery);
  EXPECT_NEAR(coverage_metrics(mesh, counts, static_cast<std::int64_t>(shots.size())).coverage_pct, moves.after_pct, 1e-6);
  // Nothing to move where nothing is open.
  const std::vector<std::uint8_t> all(static_cast<std::size_t>(mesh.num_faces()), 1);
  Segmentation again = *r.segmentation;
  GeodesicDiscs same = *r.discs;
  EXPECT_EQ(move_aims_into_gaps(mesh, caster, again, r.view->viewpoints, same, all, fill).moved, 0);
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

std::vector<std::int32_t> face_range(std::int32_t from, std::int32_t to) {  // [from, to)
  std::vector<std::int32_t> out;
  for (std::int32_t f = from; f < to; ++f) out.push_back(f);
  return out;
}

// Shots the others cover are left out, the least needed first, down to the
// target and never below it; unblowable faces need no shot; `keep` holds.
TEST(RedundantViewpoints, LeaveOutWhatTheOthersBlowDownToTheTarget) {
  const TriMesh grid = test::make_rect_grid(10, 10, 0.1, 0.1);  // 200 faces of equal area
  ASSERT_EQ(grid.num_faces(), 200);
  // 2 and 3 blow only what 0 and 1 blow.
  const std::vector<std::vector<std::int32_t>> covered = {face_range(0, 100), face_range(100, 200), face_range(50, 150),
                                                          face_range(0, 10)};
  EXPECT_EQ(redundant_viewpoints(grid, covered, {}, 100.0), (std::vector<std::int32_t>{2, 3}));
  const std::vector<std::uint8_t> keep = {0, 0, 1, 0};
  EXPECT_EQ(redundant_viewpoints(grid, covered, {}, 100.0, keep), (std::vector<std::int32_t>{3}));
  // 2 alone blows 5 faces (2.5 %): it goes only when the target allows that.
  const std::vector<std::vector<std::int32_t>> partly = {face_range(0, 100), face_range(100, 195), face_range(190, 200)};
  EXPECT_TRUE(redundant_viewpoints(grid, partly, {}, 100.0).empty());
  EXPECT_TRUE(redundant_viewpoints(grid, partly, {}, 97.6).empty());
  EXPECT_EQ(redundant_viewpoints(grid, partly, {}, 97.49), (std::vector<std::int32_t>{2}));
  // Unblowable faces count as done: then 2 is needed for nothing.
  std::vector<std::uint8_t> unblowable(200, 0);
  for (std::int32_t f = 195; f < 200; ++f) unblowable[f] = 1;
  EXPECT_EQ(redundant_viewpoints(grid, partly, unblowable, 100.0), (std::vector<std::int32_t>{2}));
  // Two that cover each other: only one of them goes (the higher id), and a
  // target missed already still lets a shot go that blows nothing alone.
  const std::vector<std::vector<std::int32_t>> twins = {face_range(0, 150), face_range(0, 150), face_range(0, 100)};
  EXPECT_EQ(redundant_viewpoints(grid, twins, {}, 99.0), (std::vector<std::int32_t>{1, 2}));
}

// A left-out cluster's faces go to the neighbour of its part with the
// longest border (ties to the lower id); the rest are renumbered in order
// and keep their generators; one with no neighbour in its part stays.
TEST(RedundantViewpoints, DropClustersGivesTheFacesToTheLongestBorder) {
  const TriMesh grid = test::make_rect_grid(6, 2, 0.06, 0.02);  // cells (i, j), faces 2 (j * 6 + i) + {0, 1}
  auto cell_of = [](std::int32_t f) { return std::pair{(f / 2) % 6, (f / 2) / 6}; };
  // Columns: A = 0–1, B = 2, C = 3–5, and B also takes cell (3, 0): its
  // border with C (right of (2, 1), right and top of (3, 0)) is longer
  // than with A (left of column 2).
  auto label = [&](std::int32_t f) {
    const auto [i, j] = cell_of(f);
    if (i < 2) return 0;
    if (i == 2 || (i == 3 && j == 0)) return 1;
    return 2;
  };
  Segmentation seg;
  for (std::int32_t f = 0; f < grid.num_faces(); ++f) seg.face_cluster.push_back(label(f));
  seg.clusters.resize(3);
  for (std::int32_t c = 0; c < 3; ++c) {
    seg.clusters[c].id = c;
    for (std::int32_t f = 0; f < grid.num_faces(); ++f)
      if (seg.face_cluster[f] == c) seg.clusters[c].generator_face = f;
    seg.clusters[c].generator = grid.centroid(seg.clusters[c].generator_face);
  }
  seg.num_parts = 1;
  Segmentation dropped = seg;
  std::vector<std::int32_t> new_id;
  ASSERT_EQ(drop_clusters(grid, dropped, std::vector<std::int32_t>{1}, new_id), 1);
  EXPECT_EQ(new_id, (std::vector<std::int32_t>{0, -1, 1}));
  ASSERT_EQ(dropped.clusters.size(), 2u);
  EXPECT_EQ(dropped.clusters[1].generator_face, seg.clusters[2].generator_face);
  for (std::int32_t f = 0; f < grid.num_faces(); ++f) {
    EXPECT_EQ(dropped.face_cluster[f], seg.face_cluster[f] == 0 ? 0 : 1) << "face " << f;
  }
  EXPECT_EQ(dropped.clusters[0].num_faces + dropped.clusters[1].num_faces, grid.num_faces());
  EXPECT_EQ(dropped.clusters[0].neighbors, (std::vector<std::int32_t>{1}));
  // Dropping two neighbours at once: C waits for B to join A, then follows.
  Segmentation both = seg;
  ASSERT_EQ(drop_clusters(grid, both, std::vector<std::int32_t>{1, 2}, new_id), 2);
  ASSERT_EQ(both.clusters.size(), 1u);
  for (const std::int32_t c : both.face_cluster) EXPECT_EQ(c, 0);
  // B in a part of its own: nothing of its part touches it, so it stays.
  Segmentation apart = seg;
  apart.clusters[1].part = 1;
  apart.num_parts = 2;
  EXPECT_EQ(drop_clusters(grid, apart, std::vector<std::int32_t>{1}, new_id), 0);
  EXPECT_EQ(apart.clusters.size(), 3u);
  EXPECT_EQ(apart.face_cluster, seg.face_cluster);
}

// The plan leaves redundant shots out and still meets its target, with the
// viewpoints one per cluster, numbered densely.
TEST(RedundantViewpoints, ThePlanStillMeetsItsTarget) {
  const TriMesh hole = test::make_deep_hole();  // 10 faces: each wall's shots overlap
  const PlanResult r = view_plan(hole, "redundant_hole", {});
  PlanOptions without;
  without.fill_in.drop_redundant = false;
  const PlanResult all = view_plan(hole, "redundant_hole_all", without);
  EXPECT_EQ(all.redundant_viewpoints, 0);
  EXPECT_GT(r.redundant_viewpoints, 0);
  EXPECT_GE(planned_or_unblowable_pct(r), 99.5);
  EXPECT_EQ(r.view->viewpoints.size() + static_cast<std::size_t>(r.redundant_viewpoints),
            static_cast<std::size_t>(r.ccvt_clusters) + r.fill_in->shots.size());
  EXPECT_EQ(all.view->viewpoints.size(), static_cast<std::size_t>(all.ccvt_clusters) + all.fill_in->shots.size());
  EXPECT_EQ(r.segmentation->clusters.size(), r.view->viewpoints.size());
  for (std::size_t c = 0; c < r.segmentation->clusters.size(); ++c) EXPECT_EQ(r.segmentation->clusters[c].id, static_cast<std::int32_t>(c));
  std::printf("[redundant] deep hole: %d of %zu viewpoints left out\n", r.redundant_viewpoints, all.view->viewpoints.size());
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

// Tightening: fewer shots for the same target, and the view stage, which
// measures the tightened plan again, finds what the moves were priced on.
TEST(Tighten, FewerShotsForTheSameTargetAndTheViewStageAgrees) {
  const TriMesh sphere = test::make_icosphere(5, 0.05);
  PlanOptions loose;
  loose.fill_in.tighten_rounds = 0;
  const PlanResult before = view_plan(sphere, "tighten_sphere_loose", loose);
  const PlanResult after = view_plan(sphere, "tighten_sphere", {});
  ASSERT_TRUE(after.tightening.has_value());
  EXPECT_FALSE(before.tightening.has_value());
  const Tightening& t = *after.tightening;
  std::printf("[tighten] sphere: %zu -> %zu viewpoints, %d rounds, %d tried, %d moves, %.3f -> %.3f %%\n",
              before.view->viewpoints.size(), after.view->viewpoints.size(), t.rounds, t.tried, t.moved, t.before_pct,
              t.after_pct);
  EXPECT_TRUE(t.kept);
  EXPECT_GT(t.moved, 0);
  EXPECT_FALSE(t.dropped.empty());
  EXPECT_EQ(after.view->viewpoints.size() + t.dropped.size(), before.view->viewpoints.size());
  EXPECT_GE(planned_or_unblowable_pct(before), 99.5);
  EXPECT_GE(planned_or_unblowable_pct(after), 99.5);
  EXPECT_GE(t.after_pct, 99.5);
  // What the moves counted is what the view stage measures.
  EXPECT_NEAR(planned_or_unblowable_pct(after), t.after_pct, 1e-6);
  // Every disc is its generator's exact one, and every jet a unit normal the
  // view stage aims along.
  const TriMesh& mesh = after.input.mesh;
  for (const Cluster& c : after.segmentation->clusters) {
    const GeodesicDisc exact = geodesic_disc(mesh, {c.generator_face, c.generator_barycentric},
                                             c.standoff_m > 0.0 ? Nozzle{}.radius_at(c.standoff_m) : Nozzle{}.radius_m);
    EXPECT_EQ(after.discs->faces[static_cast<std::size_t>(c.id)], exact.faces) << c.id;
    EXPECT_NEAR(c.normal.norm(), 1.0, 1e-9);
    EXPECT_EQ(after.segmentation->face_cluster[c.generator_face], c.id);
  }
  // The same bytes again, whatever ran before.
  const PlanResult again = view_plan(sphere, "tighten_sphere_again", {});
  ASSERT_EQ(again.segmentation->clusters.size(), after.segmentation->clusters.size());
  EXPECT_EQ(again.segmentation->face_cluster, after.segmentation->face_cluster);
  for (std::size_t c = 0; c < after.segmentation->clusters.size(); ++c) {
    EXPECT_EQ(again.segmentation->clusters[c].generator_face, after.segmentation->clusters[c].generator_face);
    EXPECT_EQ(again.segmentation->clusters[c].normal, after.segmentation->clusters[c].normal);
  }
}

// The work budget stops the searches where the count says, not the clock;
// the shots tried are never more than the plan had.
TEST(Tighten, TheWorkBudgetAndTheRoundsBoundIt) {
  const TriMesh sphere = test::make_icosphere(5, 0.05);
  PlanOptions small;
  small.fill_in.tighten_work = 1;
  const PlanResult one = view_plan(sphere, "tighten_budget", small);
  ASSERT_TRUE(one.tightening.has_value());
  EXPECT_EQ(one.tightening->rounds, 1);
  EXPECT_GT(one.tightening->work, 0);
  EXPECT_GE(planned_or_unblowable_pct(one), 99.5);
  PlanOptions two;
  two.fill_in.tighten_rounds = 2;
  const PlanResult r = view_plan(sphere, "tighten_two", two);
  EXPECT_LE(r.tightening->rounds, 2);
  EXPECT_LE(r.tightening->tried, static_cast<std::int32_t>(r.view->viewpoints.size() + r.tightening->dropped.size()));
  EXPECT_GE(planned_or_unblowable_pct(r), 99.5);
  // A part a few footprints across is not tightened.
  const PlanResult hole = view_plan(test::make_deep_hole(), "tighten_hole", {});
  EXPECT_LT(hole.view->viewpoints.size(), 20u);
  EXPECT_FALSE(hole.tightening.has_value());
}

}  // namespace
}  // namespace coverpath

namespace coverpath {
namespace {

// Issue 12's goal on the Bunny: planned coverage ≥ 99.5 % with at most
// 1.30 · A/σe viewpoints (473) and a planned overlap of at most 30 %, and the
// tightening is what takes it there (the plan before it needs 496).
TEST(Tighten, TheBunnyMeetsTheCoverageGoal) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the whole Bunny through the view stage twice is too slow under the sanitizers";
#endif
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  PlanOptions options;
  options.stages = {Stage::kMesh, Stage::kSegment, Stage::kView};
  const PlanResult r = run_plan(dir / "bun_zipper.ply", options);
  options.fill_in.tighten_rounds = 0;
  const PlanResult loose = run_plan(dir / "bun_zipper.ply", options);
  const double disc = Nozzle{}.footprint_m2(), area = r.input.mesh.total_area();
  const auto viewpoints = static_cast<double>(r.view->viewpoints.size());
  std::printf("[tighten] Bunny: %zu viewpoints (%zu before), planned %.2f %%, overlap %.1f %% (%.1f %% before)\n",
              r.view->viewpoints.size(), loose.view->viewpoints.size(), r.planned_coverage->coverage_pct,
              r.planned_coverage->overlap_pct, loose.planned_coverage->overlap_pct);
  EXPECT_GE(r.planned_coverage->coverage_pct, 99.5);
  EXPECT_LE(unblowable_share(r).coverage_pct, 0.5);
  EXPECT_LE(viewpoints, 1.30 * area / disc);
  EXPECT_LE(r.planned_coverage->overlap_pct, 30.0);
  EXPECT_LT(r.view->viewpoints.size(), loose.view->viewpoints.size());
  EXPECT_GE(viewpoints, Nozzle{}.covering_bound(area) * 0.999) << "fewer than the covering bound cannot cover";
}

// A printed part of large faces (tiny_prusa_y_belt_idler: 2,464 faces, some
// of 160 mm²) whose clusters' rays are blocked: their generator faces take
// no fill-in aim, so before turn_to_clear_jets the plan stopped at 91.6 %
// with "no candidate shot blows what is left". Turned, each such cluster's
// shot blows its own generator face, and the part meets its target.
TEST(TurnToClearJets, AnOpenGeneratorFaceIsBlownAlongItsClearJet) {
  const fs::path dir = test::catalogue_dir();
  if (dir.empty()) GTEST_SKIP() << test::kNoCatalogue;
  PlanOptions options;
  options.stages = {Stage::kMesh, Stage::kSegment, Stage::kView};
  const PlanResult r = run_plan(dir / "tiny_prusa_y_belt_idler.stl", options);
  std::printf("[turn] belt idler: %d turned, %zu viewpoints, planned + unblowable %.2f %%\n", r.turned_to_clear_jets,
              r.view->viewpoints.size(), planned_or_unblowable_pct(r));
  EXPECT_GT(r.turned_to_clear_jets, 0);
  EXPECT_GE(planned_or_unblowable_pct(r), 99.5);
  // The turned clusters aim at their generator face's centroid along a
  // clear jet: the view stage finds each of them clear.
  std::int32_t at_centroid = 0;
  for (const Viewpoint& v : r.view->viewpoints) {
    const Cluster& c = r.segmentation->clusters[static_cast<std::size_t>(v.cluster)];
    if (!c.fill_in && c.generator_barycentric.isApproxToConstant(1.0 / 3.0) && v.status == ViewStatus::kClear) ++at_centroid;
  }
  EXPECT_GT(at_centroid, 0);
}

}  // namespace
}  // namespace coverpath
