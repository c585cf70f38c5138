// coverpath's Python bindings (docs/python.md): the extension module
// coverpath._coverpath, which python/coverpath/__init__.py re-exports.
//
// Arrays go out as numpy views on the C++ objects' own memory (read only,
// kept alive by the object), and scalars as plain Python values. The long
// calls release the GIL, and a progress callback, or Ctrl-C, is heard
// between steps of a stage.

#include "coverpath/core/exceptions.h"
#include "coverpath/io/json.h"
#include "coverpath/io/artifacts.h"
#include "coverpath/io/mesh_report.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/pipeline.h"
#include "coverpath/robot/cell.h"
#include "coverpath/segment/ccvt.h"
#include "coverpath/segment/segmentation_io.h"
#include "coverpath/version.h"

#include "bindings.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>

namespace coverpath::python {
namespace {

// An (n, 3) array of `dtype` from `object`, or a ValueError naming `what`.
template <class T>
py::array_t<T, py::array::c_style | py::array::forcecast> checked_rows(const py::handle& object, const char* what, const char* kind) {
  const py::array any = py::array::ensure(object);
  if (!any) throw py::value_error(std::string(what) + " must be a numpy array (or convertible to one)");
  if (any.ndim() != 2 || any.shape(1) != 3) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < any.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(any.shape(d));
    throw py::value_error(std::string(what) + " must have shape (n, 3), not " + shape + (any.ndim() == 1 ? ",)" : ")"));
  }
  const char k = any.dtype().kind();
  const bool fits = std::is_floating_point_v<T> ? (k == 'f' || k == 'i' || k == 'u') : (k == 'i' || k == 'u');
  if (!fits) {
    throw py::value_error(std::string(what) + " must hold " + kind + ", not dtype " +
                          py::str(any.dtype()).cast<std::string>());
  }
  if constexpr (std::is_integral_v<T>) {
    if (any.size() > 0) {
      const py::object lo = any.attr("min")(), hi = any.attr("max")();
      if (lo.cast<long long>() < 0 || hi.cast<long long>() > std::numeric_limits<std::int32_t>::max()) {
        throw py::value_error(std::string(what) + " must hold indices in [0, 2^31)");
      }
    }
  }
  // A C-ordered array of T already is used as it is; any other is converted once.
  auto rows = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(any);
  if (!rows) throw py::value_error(std::string(what) + " could not be converted to " + kind);
  return rows;
}

// The arrays a mesh reads in place, released under the GIL whichever thread
// lets go of the mesh last.
struct HeldArrays {
  py::object vertices, faces;
};

Mesh mesh_from_arrays(const py::handle& v_object, const py::handle& f_object) {
  const auto v = checked_rows<double>(v_object, "V", "numbers (float64)");
  const auto f = checked_rows<std::int32_t>(f_object, "F", "integer vertex indices (int32)");
  const VerticesView vertices(v.data(), v.shape(0), 3);
  const FacesView faces(f.data(), f.shape(0), 3);
  if (faces.rows() == 0) throw py::value_error("F has no faces: coverpath needs a triangle mesh");
  if (faces.maxCoeff() >= vertices.rows()) {
    throw py::value_error("F names vertex " + std::to_string(faces.maxCoeff()) + ", but V has " +
                          std::to_string(vertices.rows()) + " vertices");
  }
  // The mesh reads the arrays where they are (float64 and int32, C order:
  // no copy; others were converted once above), so they must not change
  // under it: they become read-only.
  for (const py::array& a : {py::array(v), py::array(f)}) {
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  }
  std::shared_ptr<const void> owner(new HeldArrays{v, f}, [](const HeldArrays* held) {
    py::gil_scoped_acquire gil;
    delete held;
  });
  auto loaded = std::make_shared<LoadedMesh>();
  try {
    loaded->mesh = TriMesh(vertices, faces, std::move(owner));
  } catch (const Error& e) {
    throw py::value_error(std::string("V, F: ") + e.what());
  }
  loaded->report = analyze_mesh(loaded->mesh);
  loaded->units = Units::kMetres;
  loaded->units_reason = "given (arrays are in metres)";
  return Mesh{std::move(loaded)};
}

// Sets CcvtOptions fields from keyword arguments named as the struct's fields.
void apply_segment_options(CcvtOptions& o, const py::kwargs& kwargs, std::set<std::string>& used) {
  auto take = [&](const char* name, auto& field) {
    if (!kwargs.contains(name)) return;
    field = kwargs[name].cast<std::remove_reference_t<decltype(field)>>();
    used.insert(name);
  };
  take("num_clusters", o.num_clusters);
  take("clusters_per_disc", o.clusters_per_disc);
  take("feature_angle_rad", o.feature_angle_rad);
  take("min_region_discs", o.min_region_discs);
  take("nozzle_radius_m", o.nozzle_radius_m);
  take("alpha1_m", o.alpha1_m);
  take("alpha2", o.alpha2);
  take("alpha3", o.alpha3);
  take("alpha4", o.alpha4);
  take("max_iterations", o.max_iterations);
  take("tolerance", o.tolerance);
  take("seed", o.seed);
  take("unreach_angle_rad", o.unreach_angle_rad);
  if (kwargs.contains("metric")) {
    o.metric = parse_metric(kwargs["metric"].cast<std::string>());
    used.insert("metric");
  }
  if (kwargs.contains("init")) {
    const auto init = kwargs["init"].cast<std::string>();
    if (init != "kmeans++" && init != "random") throw OptionError("init must be 'kmeans++' or 'random', not '" + init + "'");
    o.init = init == "random" ? CcvtInit::kRandom : CcvtInit::kKMeansPlusPlus;
    used.insert("init");
  }
}

SegmentationResult make_segmentation(Segmentation seg, std::shared_ptr<const LoadedMesh> loaded, CcvtOptions options) {
  SegmentationResult r;
  options.on_progress = {};
  r.options = options;
  r.loaded = std::move(loaded);
  for (const Cluster& c : seg.clusters) {
    r.generators.push_back(c.generator);
    r.normals.push_back(c.normal);
    r.generator_faces.push_back(c.generator_face);
    r.areas.push_back(c.area_m2);
  }
  r.seg = std::make_shared<const Segmentation>(std::move(seg));
  return r;
}

SegmentationResult segment(const Mesh& mesh, const py::object& progress, const py::kwargs& kwargs) {
  CcvtOptions options;
  std::set<std::string> used;
  apply_segment_options(options, kwargs, used);
  refuse_unknown(kwargs, used, "segment");
  const Progress report(progress);
  options.on_progress = [&report](double f) { report("segment", f); };
  Segmentation seg;
  {
    py::gil_scoped_release release;
    seg = segment_ccvt(mesh.mesh(), options);
  }
  return make_segmentation(std::move(seg), mesh.loaded, options);
}

struct Plan {
  std::shared_ptr<const PlanResult> result;
  PlanOptions options;
  std::vector<std::pair<std::string, std::string>> files;  // the artifacts, made once
};

Stage parse_stage(const std::string& name) {
  if (name == "segment") return Stage::kSegment;
  if (name == "tour") return Stage::kTour;
  if (name == "view") return Stage::kView;
  if (name == "robot") return Stage::kRobot;
  throw OptionError("stages are 'segment', 'tour', 'view' and 'robot', not '" + name + "'");
}

Plan plan(const py::object& part, const py::object& cell, const std::string& units, bool repair,
          const std::vector<std::string>& stages, bool paper, double coverage_target_pct, bool beyond_reach,
          double max_work, const py::object& progress, const py::kwargs& kwargs) {
  PlanOptions options;
  const Mesh* mesh = py::isinstance<Mesh>(part) ? &part.cast<const Mesh&>() : nullptr;
  if (mesh != nullptr && (repair || units != "auto")) {
    throw OptionError("plan(mesh): units and repair belong to read_mesh; pass them there, or pass a file path");
  }
  options.read = mesh != nullptr ? ReadOptions{.units = mesh->loaded->units, .repair = mesh->repaired}
                                 : ReadOptions{.units = parse_units(units), .repair = repair};
  const std::filesystem::path path = mesh != nullptr ? std::filesystem::path() : part.cast<std::filesystem::path>();
  options.stages = {Stage::kMesh};
  for (const std::string& s : stages) {
    // A stage's prerequisites run too, as on the command line.
    const Stage stage = parse_stage(s);
    for (Stage before : {Stage::kSegment, Stage::kTour, Stage::kView, Stage::kRobot}) {
      if (before <= stage && (before != Stage::kTour || stage != Stage::kView)) options.stages.insert(before);
    }
  }
  // As the command line: CcvtOptions' own defaults, then the method of a
  // plan that has viewpoints; keywords given override both.
  options.segment = CcvtOptions{};
  const bool view = options.runs(Stage::kView) || options.runs(Stage::kRobot);
  if (!view) {
    options.coverage_target_pct = 0.0;
  } else if (paper) {
    use_paper_method(options);
  } else {
    options.coverage_target_pct = coverage_target_pct;
    use_coverage_method(options, CoverageMethod::kShape);
  }
  std::set<std::string> used;
  apply_segment_options(options.segment, kwargs, used);
  refuse_unknown(kwargs, used, "plan");
  options.nozzle.radius_m = options.segment.nozzle_radius_m;
  if (!cell.is_none()) {
    CellFile file = read_cell_file(cell.cast<std::filesystem::path>());
    options.cell = std::move(file.cell);
    options.robot = file.robot;
  }
  options.beyond_reach = beyond_reach;
  options.max_work = max_work;
  const Progress report(progress);
  Plan out;
  {
    py::gil_scoped_release release;
    const ProgressFn hear = [&report](std::string_view stage, double f) { report(stage, f); };
    PlanResult result = mesh != nullptr ? run_plan(*mesh->loaded, options, hear) : run_plan(path, options, hear);
    out.files = plan_artifacts(result, options);
    out.result = std::make_shared<const PlanResult>(std::move(result));
  }
  out.options = options;
  return out;
}

const std::string& artifact(const Plan& p, const std::string& name) {
  for (const auto& [file, bytes] : p.files) {
    if (file == name) return bytes;
  }
  throw py::key_error("this plan has no " + name + " (its stages did not make it)");
}

py::object plan_report(const Plan& p) { return py::module_::import("json").attr("loads")(artifact(p, "report.json")); }

}  // namespace
}  // namespace coverpath::python

PYBIND11_MODULE(_coverpath, m) {
  using namespace coverpath;
  using namespace coverpath::python;
  m.doc() = "coverpath: coverage path planning on 3D surfaces (docs/python.md)";
  m.attr("__version__") = kVersion;

  // The error kinds as Python exceptions, with the C++ messages. Each has
  // `kind` (the stable name of docs/cli.md) and `exit_code`.
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<InputError> input_error(m, "InputError", error.ptr());
  static py::exception<OutputError> output_error(m, "OutputError", error.ptr());
  static py::exception<CellError> cell_error(m, "CellError", error.ptr());
  static py::exception<RefusedError> refused_error(m, "RefusedError", error.ptr());
  static py::exception<OptionError> option_error(m, "OptionError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    auto raise = [](const py::object& type, const Error& e) {
      py::object exception = type(e.what());
      exception.attr("kind") = to_string(e.kind());
      exception.attr("exit_code") = exit_code(e.kind());
      PyErr_SetObject(type.ptr(), exception.ptr());
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      raise(input_error, e);
    } catch (const OutputError& e) {
      raise(output_error, e);
    } catch (const CellError& e) {
      raise(cell_error, e);
    } catch (const RefusedError& e) {
      raise(refused_error, e);
    } catch (const OptionError& e) {
      raise(option_error, e);
    } catch (const Error& e) {
      raise(error, e);
    }
  });

  py::class_<Mesh>(m, "Mesh", "A triangle mesh in metres: V (#V x 3 float64) and F (#F x 3 int32)")
      .def(py::init(&mesh_from_arrays), py::arg("V"), py::arg("F"),
           "A mesh from arrays in metres, read in place: float64 V and int32 F in C order are not copied (others "
           "are converted once) and become read-only. A bad shape, dtype or index is a ValueError")
      .def_property_readonly(
          "V", [](const py::object& self) {
            const Mesh& mesh = self.cast<const Mesh&>();
            return view(mesh.mesh().vertices().data(), mesh.mesh().num_vertices(), 3, self);
          },
          "Vertices (read-only view, metres)")
      .def_property_readonly(
          "F", [](const py::object& self) {
            const Mesh& mesh = self.cast<const Mesh&>();
            return view(mesh.mesh().faces().data(), mesh.mesh().num_faces(), 3, self);
          },
          "Faces (read-only view)")
      .def_property_readonly("num_vertices", [](const Mesh& mesh) { return mesh.mesh().num_vertices(); })
      .def_property_readonly("num_faces", [](const Mesh& mesh) { return mesh.mesh().num_faces(); })
      .def_property_readonly("area_m2", [](const Mesh& mesh) { return mesh.mesh().total_area(); })
      .def_property_readonly("diagonal_m", [](const Mesh& mesh) { return mesh.mesh().diagonal(); })
      .def_property_readonly("report", [](const Mesh& mesh) { return to_python(to_json(mesh.loaded->report)); },
                             "The defect report (docs/io.md) as a dict")
      .def_property_readonly(
          "path", [](const Mesh& mesh) -> py::object {
            return mesh.loaded->path.empty() ? py::none() : py::cast(mesh.loaded->path);
          })
      .def_property_readonly("units", [](const Mesh& mesh) { return std::string(to_string(mesh.loaded->units)); })
      .def_property_readonly("units_reason", [](const Mesh& mesh) { return mesh.loaded->units_reason; })
      .def("__repr__", [](const Mesh& mesh) {
        return "<coverpath.Mesh " + std::to_string(mesh.mesh().num_vertices()) + " vertices, " +
               std::to_string(mesh.mesh().num_faces()) + " faces>";
      });

  m.def(
      "read_mesh",
      [](const std::filesystem::path& path, const std::string& units, bool repair) {
        const ReadOptions options{.units = parse_units(units), .repair = repair};
        std::shared_ptr<LoadedMesh> loaded;
        {
          py::gil_scoped_release release;
          loaded = std::make_shared<LoadedMesh>(read_mesh(path, options));
        }
        return Mesh{std::move(loaded), repair};
      },
      py::arg("path"), py::arg("units") = "auto", py::arg("repair") = false,
      "Reads STL, PLY, OBJ, OFF or 3MF into metres (units: auto, m, mm, cm, in)");

  py::class_<SegmentationResult>(m, "Segmentation", "The clusters of segment()")
      .def_property_readonly(
          "labels", [](const py::object& self) {
            const auto& s = self.cast<const SegmentationResult&>();
            return view(s.seg->face_cluster.data(), static_cast<py::ssize_t>(s.seg->face_cluster.size()), 0, self);
          },
          "Per face, its cluster (int32)")
      .def_property_readonly("generators", [](const SegmentationResult& s) { return rows_of(s.generators); },
                             "Per cluster, its generator z_i on the surface (metres)")
      .def_property_readonly("normals", [](const SegmentationResult& s) { return rows_of(s.normals); },
                             "Per cluster, its proxy normal (unit)")
      .def_property_readonly(
          "generator_faces", [](const py::object& self) {
            const auto& s = self.cast<const SegmentationResult&>();
            return view(s.generator_faces.data(), static_cast<py::ssize_t>(s.generator_faces.size()), 0, self);
          })
      .def_property_readonly(
          "areas_m2", [](const py::object& self) {
            const auto& s = self.cast<const SegmentationResult&>();
            return view(s.areas.data(), static_cast<py::ssize_t>(s.areas.size()), 0, self);
          })
      .def_property_readonly("num_clusters", [](const SegmentationResult& s) { return s.seg->clusters.size(); })
      .def_property_readonly("iterations", [](const SegmentationResult& s) { return s.seg->iterations; })
      .def_property_readonly("converged", [](const SegmentationResult& s) { return s.seg->converged; })
      .def_property_readonly("energy", [](const SegmentationResult& s) { return s.seg->energy; })
      .def_property_readonly("warnings", [](const SegmentationResult& s) { return s.seg->warnings; })
      .def("to_dict", [](const SegmentationResult& s) { return to_python(segmentation_to_json(*s.seg, s.options)); },
           "segmentation.json's content")
      .def(
          "write", [](const SegmentationResult& s, const std::filesystem::path& path) {
            write_file_atomic(path, dump_json(segmentation_to_json(*s.seg, s.options)));
          },
          py::arg("path"), "Writes segmentation.json to `path`");

  m.def("segment", &segment, py::arg("mesh"), py::kw_only(), py::arg("progress") = py::none(),
        "The CCVT segmentation (docs/segment.md). Keywords as CcvtOptions' fields, with its defaults: "
        "num_clusters, clusters_per_disc, feature_angle_rad, min_region_discs, nozzle_radius_m, metric, alpha1_m, "
        "alpha2, alpha3, alpha4, init, max_iterations, tolerance, seed, unreach_angle_rad. `progress(stage, "
        "fraction)` is called as it goes. The GIL is released while it runs.");

  py::class_<Plan>(m, "Plan", "The result of plan(): report and artifacts")
      .def_property_readonly("report", &plan_report, "report.json's content")
      .def("to_dict", &plan_report, "report.json's content")
      .def(
          "artifact",
          [](const Plan& p, const std::string& name) { return py::bytes(artifact(p, name)); }, py::arg("name"),
          "One artifact's bytes, by file name (docs/artifacts.md)")
      .def_property_readonly("artifact_names",
                             [](const Plan& p) {
                               std::vector<std::string> names;
                               for (const auto& [name, bytes] : p.files) names.push_back(name);
                               return names;
                             })
      .def_property_readonly("labels",
                             [](const py::object& self) -> py::object {
                               const Plan& p = self.cast<const Plan&>();
                               if (!p.result->segmentation) return py::none();
                               const auto& labels = p.result->segmentation->face_cluster;
                               return view(labels.data(), static_cast<py::ssize_t>(labels.size()), 0, self);
                             })
      .def_property_readonly("generators",
                             [](const Plan& p) -> py::object {
                               if (!p.result->segmentation) return py::none();
                               std::vector<Eigen::Vector3d> g;
                               for (const Cluster& c : p.result->segmentation->clusters) g.push_back(c.generator);
                               return rows_of(g);
                             })
      .def_property_readonly("tour_polyline",
                             [](const Plan& p) -> py::object {
                               if (!p.result->tour) return py::none();
                               return rows_of(p.result->tour->polyline);
                             })
      .def_property_readonly("viewpoint_tips",
                             [](const Plan& p) -> py::object {
                               if (!p.result->view) return py::none();
                               std::vector<Eigen::Vector3d> tips;
                               for (const Viewpoint& v : p.result->view->viewpoints) tips.push_back(v.position);
                               return rows_of(tips);
                             })
      .def_property_readonly("viewpoint_directions",
                             [](const Plan& p) -> py::object {
                               if (!p.result->view) return py::none();
                               std::vector<Eigen::Vector3d> d;
                               for (const Viewpoint& v : p.result->view->viewpoints) d.push_back(v.direction);
                               return rows_of(d);
                             })
      .def(
          "write",
          [](const Plan& p, const std::filesystem::path& out_dir, bool force) {
            prepare_output_dir(out_dir, force);
            for (const auto& [name, bytes] : p.files) write_file_atomic(out_dir / name, bytes);
          },
          py::arg("out_dir"), py::arg("force") = false, "Writes every artifact into `out_dir`, report.json last");

  m.def("plan", &plan, py::arg("part"), py::kw_only(), py::arg("cell") = py::none(), py::arg("units") = "auto",
        py::arg("repair") = false,
        py::arg("stages") = std::vector<std::string>{"segment", "tour", "view", "robot"}, py::arg("paper") = false,
        py::arg("coverage_target_pct") = 99.5, py::arg("beyond_reach") = false, py::arg("max_work") = 2e7,
        py::arg("progress") = py::none(),
        "The pipeline on a mesh file or a Mesh, as `coverpath plan` runs it (docs/cli.md). `cell` is a cell YAML path; "
        "segmentation keywords as segment(). The GIL is released while it runs; Ctrl-C stops it.");

  bind_stages(m);
}
