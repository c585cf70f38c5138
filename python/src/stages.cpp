// The pipeline's stages one at a time (docs/python.md, "Stage by stage"):
// cluster_geodesics, tour, plan_viewpoints, plan_robot and metrics, each with
// keyword options named and defaulted as the C++ Options struct's fields.
// Each result keeps what it was made from, so a later stage can check that it
// is handed the results of one mesh and one segmentation.

#include "bindings.h"

#include "coverpath/core/exceptions.h"

#include "coverpath/geodesic/cgal_geodesic.h"
#include "coverpath/geodesic/cluster_geodesics.h"
#include "coverpath/geodesic/exact_geodesic.h"
#include "coverpath/metrics/coverage.h"
#include "coverpath/metrics/delivered_coverage.h"
#include "coverpath/robot/cell.h"
#include "coverpath/robot/robot_io.h"
#include "coverpath/robot/robot_plan.h"
#include "coverpath/tour/coverage_tour.h"
#include "coverpath/tour/tour_io.h"
#include "coverpath/view/ray_caster.h"
#include "coverpath/view/view_io.h"
#include "coverpath/view/viewpoints.h"

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <span>

namespace coverpath::python {
namespace {

// Keyword arguments read into an Options struct, by field name; any other
// keyword is a TypeError, as for a Python function.
class Keywords {
 public:
  Keywords(const py::kwargs& kwargs, const char* function) : kwargs_(kwargs), function_(function) {}
  template <class T>
  void take(const char* name, T& field) {
    if (!kwargs_.contains(name)) return;
    field = kwargs_[name].cast<T>();
    used_.insert(name);
  }
  void finish() const { refuse_unknown(kwargs_, used_, function_); }

 private:
  const py::kwargs& kwargs_;
  const char* function_;
  std::set<std::string> used_;
};

// The file faces of a repaired mesh (artifacts index the file), else none.
std::span<const std::int32_t> file_faces(const Mesh& mesh) {
  return mesh.repaired ? std::span<const std::int32_t>(mesh.loaded->original_face) : std::span<const std::int32_t>();
}

void check_same(const std::shared_ptr<const LoadedMesh>& a, const std::shared_ptr<const LoadedMesh>& b,
                const char* what) {
  if (a != b) throw py::value_error(std::string(what) + " was made for another mesh than the one given");
}
void check_same(const std::shared_ptr<const Segmentation>& a, const std::shared_ptr<const Segmentation>& b,
                const char* what) {
  if (a != b) throw py::value_error(std::string(what) + " was made for another segmentation than the one given");
}

py::dict coverage_dict(const CoverageMetrics& m) {
  py::dict d;
  d["coverage_pct"] = m.coverage_pct;
  d["overlap_pct"] = m.overlap_pct;
  d["coverage_faces_pct"] = m.coverage_faces_pct;
  d["overlap_faces_pct"] = m.overlap_faces_pct;
  d["viewpoints"] = m.viewpoints;
  return d;
}

// A copy of a per-item vector as a 1-D numpy array.
template <class T>
py::array column(const std::vector<T>& values) {
  py::array_t<T> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

// --- geodesics ---------------------------------------------------------------

struct GeodesicsResult {
  std::shared_ptr<const ClusterGeodesics> geodesics;
  std::shared_ptr<const LoadedMesh> loaded;
  std::shared_ptr<const Segmentation> seg;
};

GeodesicsResult cluster_geodesics_py(const Mesh& mesh, const SegmentationResult& seg, const std::string& kernel,
                                     const py::object& progress, const py::kwargs& kwargs) {
  check_same(seg.loaded, mesh.loaded, "the segmentation");
  ClusterGeodesicsOptions options;
  options.keep_patch_distances = false;  // as the pipeline: coverage measures its own discs
  Keywords k(kwargs, "cluster_geodesics");
  k.take("keep_patch_distances", options.keep_patch_distances);
  k.take("exact_radius_m", options.exact_radius_m);
  k.take("crop_patches", options.crop_patches);
  k.take("both_ends", options.both_ends);
  k.finish();
  if (kernel == "cgal") {
    options.kernel = cgal_geodesic_kernel();
  } else if (kernel != "coverpath") {
    throw OptionError("kernel must be 'coverpath' or 'cgal', not '" + kernel + "'");
  }
  const Progress report(progress);
  options.on_progress = [&report](double f) { report("geodesics", f); };
  GeodesicsResult out;
  out.loaded = mesh.loaded;
  out.seg = seg.seg;
  {
    py::gil_scoped_release release;
    out.geodesics = std::make_shared<const ClusterGeodesics>(cluster_geodesics(mesh.mesh(), *seg.seg, options));
  }
  return out;
}

// --- tour --------------------------------------------------------------------

struct TourResult {
  std::shared_ptr<const CoverageTour> tour;
  GeodesicsResult geodesics;
  TourOptions options;
  std::vector<std::int32_t> file_faces;
};

TourResult tour_py(const Mesh& mesh, const SegmentationResult& seg, const GeodesicsResult& geodesics,
                   const py::object& start, const py::kwargs& kwargs) {
  check_same(seg.loaded, mesh.loaded, "the segmentation");
  check_same(geodesics.loaded, mesh.loaded, "the geodesics");
  check_same(geodesics.seg, seg.seg, "the geodesics");
  TourOptions options;
  Keywords k(kwargs, "tour");
  k.take("closed", options.closed);
  k.take("time_budget_s", options.time_budget_s);
  k.take("seed", options.seed);
  k.finish();
  if (!start.is_none()) options.start = parse_tour_start(start.cast<std::string>());
  TourResult out;
  out.geodesics = geodesics;
  out.options = options;
  const auto faces = file_faces(mesh);
  out.file_faces.assign(faces.begin(), faces.end());
  {
    py::gil_scoped_release release;
    out.tour = std::make_shared<const CoverageTour>(coverage_tour(mesh.mesh(), *seg.seg, *geodesics.geodesics, options));
  }
  return out;
}

// --- viewpoints --------------------------------------------------------------

struct ViewpointsResult {
  std::shared_ptr<const ViewResult> view;
  std::shared_ptr<const LoadedMesh> loaded;
  std::shared_ptr<const Segmentation> seg;
  ViewOptions options;
};

ViewpointsResult plan_viewpoints_py(const Mesh& mesh, const SegmentationResult& seg, const py::kwargs& kwargs) {
  check_same(seg.loaded, mesh.loaded, "the segmentation");
  ViewOptions options;
  Keywords k(kwargs, "plan_viewpoints");
  k.take("standoff_m", options.standoff_m);
  k.take("nozzle_radius_m", options.nozzle_radius_m);
  k.take("cap_angle_rad", options.cap_angle_rad);
  k.take("surface_offset_rel", options.surface_offset_rel);
  k.take("jet_visibility", options.jet_visibility);
  k.finish();
  ViewpointsResult out;
  out.loaded = mesh.loaded;
  out.seg = seg.seg;
  out.options = options;
  {
    py::gil_scoped_release release;
    out.view = std::make_shared<const ViewResult>(plan_viewpoints(mesh.mesh(), *seg.seg, options));
  }
  return out;
}

// Per viewpoint, one 3-vector picked by `get`.
template <class Get>
py::array viewpoint_rows(const ViewResult& view, Get get) {
  std::vector<Eigen::Vector3d> rows;
  rows.reserve(view.viewpoints.size());
  for (const Viewpoint& v : view.viewpoints) rows.push_back(get(v));
  return rows_of(rows);
}

// Per viewpoint, one number picked by `get`.
template <class Get>
py::array viewpoint_column(const ViewResult& view, Get get) {
  std::vector<std::decay_t<decltype(get(Viewpoint{}))>> values;
  values.reserve(view.viewpoints.size());
  for (const Viewpoint& v : view.viewpoints) values.push_back(get(v));
  return column(values);
}

// --- robot -------------------------------------------------------------------

struct RobotResult {
  std::shared_ptr<const RobotPlan> plan;
  Cell cell;
  ViewpointsResult viewpoints;
};

RobotResult plan_robot_py(const Mesh& mesh, const ViewpointsResult& viewpoints, const TourResult& tour,
                          const py::object& cell_path, const py::object& progress, const py::kwargs& kwargs) {
  check_same(viewpoints.loaded, mesh.loaded, "the viewpoints");
  check_same(tour.geodesics.loaded, mesh.loaded, "the tour");
  check_same(tour.geodesics.seg, viewpoints.seg, "the tour");
  RobotResult out;
  out.cell = default_cell();
  out.viewpoints = viewpoints;
  RobotOptions options;
  if (!cell_path.is_none()) {
    CellFile file = read_cell_file(cell_path.cast<std::filesystem::path>());
    out.cell = std::move(file.cell);
    options = file.robot;  // the cell file's planner settings, then the keywords
  }
  Keywords k(kwargs, "plan_robot");
  k.take("theta_r_rad", options.theta_r_rad);
  k.take("rotation_steps", options.rotation_steps);
  k.take("free_roll", options.free_roll);
  k.take("order_by_joint_time", options.order_by_joint_time);
  k.take("blend_rad", options.blend_rad);
  k.take("check_step_rad", options.check_step_rad);
  k.take("planner_time_s", options.planner_time_s);
  k.take("planner_range_rad", options.planner_range_rad);
  k.take("planner_checks", options.planner_checks);
  k.take("insertion_searches", options.insertion_searches);
  k.take("seed", options.seed);
  k.finish();
  options.part_closed = mesh.loaded->report.closed;
  const Progress report(progress);
  {
    py::gil_scoped_release release;
    check_cell(mesh.mesh(), out.cell, options);
    out.plan = std::make_shared<const RobotPlan>(plan_robot(mesh.mesh(), *viewpoints.view, *tour.tour, out.cell, options,
                                                            [&report](double f) { report("robot", f); }));
  }
  return out;
}

py::dict setup_trajectory(const RobotResult& r, std::size_t setup) {
  if (setup >= r.plan->setups.size()) {
    throw py::index_error("setup " + std::to_string(setup) + " of a plan with " +
                          std::to_string(r.plan->setups.size()) + " setups");
  }
  const SetupPlan& s = r.plan->setups[setup];
  const std::vector<TrajectoryPoint> points = trajectory_points(s);
  const auto n = static_cast<py::ssize_t>(points.size());
  const py::ssize_t dof = r.cell.robot.dof();
  py::array_t<double> t(n), q({n, dof}), qd({n, dof}), qdd({n, dof});
  auto tq = q.mutable_unchecked<2>(), tqd = qd.mutable_unchecked<2>(), tqdd = qdd.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const TrajectoryPoint& p = points[static_cast<std::size_t>(i)];
    t.mutable_at(i) = p.time_s;
    for (py::ssize_t j = 0; j < dof; ++j) {
      tq(i, j) = p.state.position[j];
      tqd(i, j) = p.state.velocity[j];
      tqdd(i, j) = p.state.acceleration[j];
    }
  }
  py::dict d;
  d["instruction"] = s.instruction;
  d["joint_names"] = r.cell.robot.joint_names();
  d["time_s"] = t;
  d["positions"] = q;
  d["velocities"] = qd;
  d["accelerations"] = qdd;
  d["order"] = column(s.order);
  d["execution_s"] = s.execution_s;
  return d;
}

// --- metrics -----------------------------------------------------------------

py::dict metrics_py(const Mesh& mesh, const SegmentationResult& seg, const py::object& viewpoints_object,
                    const py::object& robot_object, double nozzle_radius_m, double max_angle_rad,
                    double surface_offset_rel) {
  check_same(seg.loaded, mesh.loaded, "the segmentation");
  const ViewpointsResult* viewpoints =
      viewpoints_object.is_none() ? nullptr : &viewpoints_object.cast<const ViewpointsResult&>();
  const RobotResult* robot = robot_object.is_none() ? nullptr : &robot_object.cast<const RobotResult&>();
  if (viewpoints != nullptr) check_same(viewpoints->seg, seg.seg, "the viewpoints");
  if (robot != nullptr) check_same(robot->viewpoints.seg, seg.seg, "the robot plan");
  if (!(nozzle_radius_m > 0.0)) throw OptionError("nozzle_radius_m must be positive");
  const TriMesh& m = mesh.mesh();
  const Segmentation& s = *seg.seg;
  const DeliveryOptions delivery{.radius_m = nozzle_radius_m,
                                 .max_angle_rad = max_angle_rad,
                                 .offset_m = surface_offset_rel * m.diagonal()};
  std::vector<std::int32_t> geodesic, planned, delivered;
  CoverageMetrics geodesic_m, planned_m, delivered_m;
  {
    py::gil_scoped_release release;
    // Each generator's exact geodesic disc of radius r_c (the pipeline's rule:
    // a fill-in shot closer than r_s covers less).
    Nozzle nozzle;
    nozzle.radius_m = nozzle_radius_m;
    std::vector<SurfacePoint> points;
    std::vector<double> radii;
    for (const Cluster& c : s.clusters) {
      points.push_back({c.generator_face, c.generator_barycentric});
      radii.push_back(c.standoff_m > 0.0 ? nozzle.radius_at(c.standoff_m) : nozzle_radius_m);
    }
    const GeodesicDiscs discs = geodesic_discs(m, points, radii);
    geodesic = coverage_counts(m.num_faces(), discs.faces, discs.distances, nozzle_radius_m);
    geodesic_m = coverage_metrics(m, geodesic, static_cast<std::int64_t>(s.clusters.size()));
    if (viewpoints != nullptr || robot != nullptr) {
      const RayCaster caster(m);
      if (viewpoints != nullptr) {
        std::vector<Shot> shots;
        for (const Viewpoint& v : viewpoints->view->viewpoints) shots.push_back({v.cluster, v.position, v.direction});
        planned = delivered_counts(m, caster, discs.faces, discs.distances, shots, delivery);
        planned_m = coverage_metrics(m, planned, static_cast<std::int64_t>(shots.size()));
      }
      if (robot != nullptr) {
        std::vector<Shot> shots;
        for (const std::int32_t c : robot->plan->order) {
          const RobotViewpoint& r = robot->plan->viewpoints[static_cast<std::size_t>(c)];
          shots.push_back({c, r.chosen_position, r.chosen_direction});
        }
        delivered = delivered_counts(m, caster, discs.faces, discs.distances, shots, delivery);
        delivered_m = coverage_metrics(m, delivered, static_cast<std::int64_t>(shots.size()));
      }
    }
  }
  py::dict out, per_face;
  out["coverage"] = coverage_dict(geodesic_m);
  per_face["coverage"] = column(geodesic);
  if (viewpoints != nullptr) {
    out["planned"] = coverage_dict(planned_m);
    per_face["planned"] = column(planned);
  }
  if (robot != nullptr) {
    out["delivered"] = coverage_dict(delivered_m);
    per_face["delivered"] = column(delivered);
  }
  out["per_face"] = per_face;
  return out;
}

}  // namespace

void bind_stages(py::module_& m) {
  py::class_<GeodesicsResult>(m, "Geodesics", "The exact geodesics between adjacent clusters' generators")
      .def_property_readonly("pairs",
                             [](const GeodesicsResult& g) {
                               py::array_t<std::int32_t> out({static_cast<py::ssize_t>(g.geodesics->pairs.size()), py::ssize_t{2}});
                               auto a = out.mutable_unchecked<2>();
                               for (std::size_t i = 0; i < g.geodesics->pairs.size(); ++i) {
                                 a(static_cast<py::ssize_t>(i), 0) = g.geodesics->pairs[i].a;
                                 a(static_cast<py::ssize_t>(i), 1) = g.geodesics->pairs[i].b;
                               }
                               return out;
                             },
                             "Adjacent cluster pairs (a < b), sorted (#pairs x 2 int32)")
      .def_property_readonly("lengths_m",
                             [](const GeodesicsResult& g) {
                               std::vector<double> lengths;
                               for (const AdjacentPair& p : g.geodesics->pairs) lengths.push_back(p.length_m);
                               return column(lengths);
                             },
                             "Per pair, its geodesic length (m)")
      .def(
          "path",
          [](const GeodesicsResult& g, std::size_t i) {
            if (i >= g.geodesics->pairs.size()) throw py::index_error("pair " + std::to_string(i));
            return rows_of(g.geodesics->pairs[i].path.points);
          },
          py::arg("pair"), "The shortest path of one pair on the surface, z_a first (n x 3, metres)")
      .def_property_readonly("unreachable_pairs", [](const GeodesicsResult& g) { return g.geodesics->unreachable_pairs; })
      .def_property_readonly("seconds", [](const GeodesicsResult& g) { return g.geodesics->seconds; });

  m.def("cluster_geodesics", &cluster_geodesics_py, py::arg("mesh"), py::arg("segmentation"), py::kw_only(),
        py::arg("kernel") = "coverpath", py::arg("progress") = py::none(),
        "Algorithm 1's exact geodesics between adjacent generators (docs/tour.md). Keywords as "
        "ClusterGeodesicsOptions: exact_radius_m, crop_patches, both_ends, keep_patch_distances (default False, as "
        "the pipeline); kernel 'coverpath' or 'cgal'. The GIL is released while it runs.");

  py::class_<TourResult>(m, "Tour", "The geodesic coverage tour over the generators")
      .def_property_readonly("order", [](const TourResult& t) { return column(t.tour->order); },
                             "Cluster ids in visiting order (int32)")
      .def_property_readonly("polyline", [](const TourResult& t) { return rows_of(t.tour->polyline); },
                             "The tour on the surface (n x 3, metres)")
      .def_property_readonly("polyline_faces", [](const TourResult& t) { return column(t.tour->polyline_faces); })
      .def_property_readonly("polyline_part_starts",
                             [](const TourResult& t) { return column(t.tour->polyline_part_starts); })
      .def_property_readonly("closed", [](const TourResult& t) { return t.tour->closed; })
      .def_property_readonly("length_m", [](const TourResult& t) { return t.tour->length_m; })
      .def_property_readonly("on_surface_m", [](const TourResult& t) { return t.tour->on_surface_m; })
      .def_property_readonly("in_air_m", [](const TourResult& t) { return t.tour->in_air_m; })
      .def_property_readonly("hops", [](const TourResult& t) { return t.tour->hops; })
      .def_property_readonly("lower_bound_m", [](const TourResult& t) { return t.tour->lower_bound_m; })
      .def_property_readonly("gap_pct", [](const TourResult& t) { return t.tour->gap_pct; })
      .def_property_readonly("warnings", [](const TourResult& t) { return t.tour->warnings; })
      .def(
          "to_dict",
          [](const TourResult& t) {
            return to_python(tour_to_json(*t.tour, *t.geodesics.geodesics, t.options, t.file_faces));
          },
          "path.json's content");

  m.def("tour", &tour_py, py::arg("mesh"), py::arg("segmentation"), py::arg("geodesics"), py::kw_only(),
        py::arg("start") = py::none(),
        "The shortest tour over the generators (Algorithm 1, docs/tour.md). Keywords as TourOptions: closed, "
        "time_budget_s, seed; start as --start (a cluster id, 'x,y,z' in metres, or 'lowest', 'highest'...). The "
        "GIL is released while it runs.");

  py::class_<ViewpointsResult>(m, "Viewpoints", "One viewpoint per cluster: the nozzle's tip, jet and verdict")
      .def_property_readonly(
          "clusters", [](const ViewpointsResult& v) { return viewpoint_column(*v.view, [](const Viewpoint& p) { return p.cluster; }); })
      .def_property_readonly(
          "faces", [](const ViewpointsResult& v) { return viewpoint_column(*v.view, [](const Viewpoint& p) { return p.face; }); })
      .def_property_readonly("surface_points",
                             [](const ViewpointsResult& v) {
                               return viewpoint_rows(*v.view, [](const Viewpoint& p) { return p.surface_point; });
                             },
                             "z_i per viewpoint (metres)")
      .def_property_readonly(
          "normals", [](const ViewpointsResult& v) { return viewpoint_rows(*v.view, [](const Viewpoint& p) { return p.normal; }); })
      .def_property_readonly("positions",
                             [](const ViewpointsResult& v) {
                               return viewpoint_rows(*v.view, [](const Viewpoint& p) { return p.position; });
                             },
                             "The nozzle tips (metres)")
      .def_property_readonly("directions",
                             [](const ViewpointsResult& v) {
                               return viewpoint_rows(*v.view, [](const Viewpoint& p) { return p.direction; });
                             },
                             "The jets, tip towards the surface (unit)")
      .def_property_readonly("orientations",
                             [](const ViewpointsResult& v) {
                               py::array_t<double> out({static_cast<py::ssize_t>(v.view->viewpoints.size()), py::ssize_t{4}});
                               auto a = out.mutable_unchecked<2>();
                               for (std::size_t i = 0; i < v.view->viewpoints.size(); ++i) {
                                 const Eigen::Quaterniond& q = v.view->viewpoints[i].orientation;
                                 const auto r = static_cast<py::ssize_t>(i);
                                 a(r, 0) = q.w(), a(r, 1) = q.x(), a(r, 2) = q.y(), a(r, 3) = q.z();
                               }
                               return out;
                             },
                             "The tool frames as quaternions w, x, y, z (their z along the jet)")
      .def_property_readonly("status",
                             [](const ViewpointsResult& v) {
                               std::vector<std::string> s;
                               for (const Viewpoint& p : v.view->viewpoints) s.emplace_back(to_string(p.status));
                               return s;
                             },
                             "Per viewpoint 'clear', 'corrected' or 'occluded'")
      .def_property_readonly(
          "ray_angles_rad", [](const ViewpointsResult& v) { return viewpoint_column(*v.view, [](const Viewpoint& p) { return p.ray_angle_rad; }); })
      .def_property_readonly(
          "jet_visibility", [](const ViewpointsResult& v) { return viewpoint_column(*v.view, [](const Viewpoint& p) { return p.jet_visibility; }); })
      .def_property_readonly("num_clear", [](const ViewpointsResult& v) { return v.view->clear; })
      .def_property_readonly("num_corrected", [](const ViewpointsResult& v) { return v.view->corrected; })
      .def_property_readonly("num_occluded", [](const ViewpointsResult& v) { return v.view->occluded; })
      .def_property_readonly("jet_visibility_mean", [](const ViewpointsResult& v) { return v.view->jet_visibility_mean; })
      .def("to_dict", [](const ViewpointsResult& v) { return to_python(viewpoints_to_json(*v.view, v.options)); },
           "viewpoints.json's content (without the robot's keys)")
      .def("__len__", [](const ViewpointsResult& v) { return v.view->viewpoints.size(); });

  m.def("plan_viewpoints", &plan_viewpoints_py, py::arg("mesh"), py::arg("segmentation"), py::kw_only(),
        "One occlusion-free viewpoint per cluster (docs/view.md). Keywords as ViewOptions: standoff_m, "
        "nozzle_radius_m, cap_angle_rad, surface_offset_rel, jet_visibility. The GIL is released while it runs.");

  py::class_<RobotResult>(m, "RobotPlan", "The robot program: kept viewpoints, setups and timed trajectories")
      .def_property_readonly("order", [](const RobotResult& r) { return column(r.plan->order); },
                             "Every setup's kept clusters in execution order (int32)")
      .def_property_readonly("num_setups", [](const RobotResult& r) { return r.plan->setups.size(); })
      .def_property_readonly("reachable", [](const RobotResult& r) { return r.plan->reachable; })
      .def_property_readonly("corrected", [](const RobotResult& r) { return r.plan->corrected; })
      .def_property_readonly("unrecoverable", [](const RobotResult& r) { return r.plan->unrecoverable; })
      .def_property_readonly("execution_s", [](const RobotResult& r) { return r.plan->execution_s; })
      .def_property_readonly("warnings", [](const RobotResult& r) { return r.plan->warnings; })
      .def("trajectory", &setup_trajectory, py::arg("setup") = 0,
           "One setup's timed joint trajectory as published (time_s, positions, velocities, accelerations as numpy "
           "arrays; joint_names, order, instruction)")
      .def("to_dict", [](const RobotResult& r) { return to_python(trajectory_to_json(*r.plan, r.cell)); },
           "trajectory.json's content")
      .def("report", [](const RobotResult& r) { return to_python(robot_report(*r.plan, r.cell)); },
           "report.json's `robot` section")
      .def("csv", [](const RobotResult& r) { return trajectory_csv(*r.plan, r.cell); }, "trajectory.csv's text");

  m.def("plan_robot", &plan_robot_py, py::arg("mesh"), py::arg("viewpoints"), py::arg("tour"), py::kw_only(),
        py::arg("cell") = py::none(), py::arg("progress") = py::none(),
        "Algorithm 2: the arm's collision-free timed program (docs/robot.md). `cell` is a cell YAML path (default: "
        "the built-in UR5e cell); keywords as RobotOptions, over the cell file's: theta_r_rad, rotation_steps, "
        "free_roll, order_by_joint_time, blend_rad, check_step_rad, planner_time_s, planner_range_rad, "
        "planner_checks, insertion_searches, seed. The GIL is released while it runs; Ctrl-C stops it.");

  m.def("metrics", &metrics_py, py::arg("mesh"), py::arg("segmentation"), py::kw_only(),
        py::arg("viewpoints") = py::none(), py::arg("robot") = py::none(),
        py::arg("nozzle_radius_m") = Nozzle::kDefaultRadius, py::arg("max_angle_rad") = Nozzle::kDefaultMaxAngle,
        py::arg("surface_offset_rel") = ViewOptions{}.surface_offset_rel,
        "Coverage on the generators' exact geodesic discs of radius r_c; with `viewpoints` the planned coverage, "
        "with `robot` the delivered coverage (docs/metrics.md). Each a dict of coverage_pct, overlap_pct, "
        "coverage_faces_pct, overlap_faces_pct and viewpoints; per_face holds the counts per face.");
}

}  // namespace coverpath::python
