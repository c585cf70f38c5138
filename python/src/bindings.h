#pragma once
// What the binding files share (module.cpp, stages.cpp): numpy views, the
// Mesh and Segmentation holders, keyword checks and progress.

#include "coverpath/io/json.h"
#include "coverpath/io/read_mesh.h"
#include "coverpath/segment/ccvt.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace coverpath::python {

namespace py = pybind11;

// A JSON document as Python objects (dict, list, str, float, int, bool, None).
inline py::object to_python(const Json& json) { return py::module_::import("json").attr("loads")(json.dump()); }

// A read-only numpy view of `rows` x `cols` values at `data`, kept alive by `owner`.
template <class T>
py::array view(const T* data, py::ssize_t rows, py::ssize_t cols, const py::handle& owner) {
  py::array_t<T> out(cols > 0 ? std::vector<py::ssize_t>{rows, cols} : std::vector<py::ssize_t>{rows},
                     cols > 0 ? std::vector<py::ssize_t>{static_cast<py::ssize_t>(cols * sizeof(T)),
                                                         static_cast<py::ssize_t>(sizeof(T))}
                              : std::vector<py::ssize_t>{static_cast<py::ssize_t>(sizeof(T))},
                     data, owner);
  py::detail::array_proxy(out.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return out;
}

// A numpy array of 3-vectors, copied from `points` (for data that is not
// stored as one block).
inline py::array rows_of(const std::vector<Eigen::Vector3d>& points) {
  py::array_t<double> out({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  auto a = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) a(static_cast<py::ssize_t>(i), k) = points[i][k];
  }
  return out;
}

// The mesh a user holds: the C++ mesh and what was said about it.
struct Mesh {
  std::shared_ptr<const LoadedMesh> loaded;
  bool repaired = false;  //!< read with repair=True: the artifacts index the file's faces
  const TriMesh& mesh() const { return loaded->mesh; }
};

inline void refuse_unknown(const py::kwargs& kwargs, const std::set<std::string>& used, const char* function) {
  for (const auto& [key, value] : kwargs) {
    const auto name = key.cast<std::string>();
    if (!used.contains(name)) {
      throw py::type_error(std::string(function) + "() got an unexpected keyword argument '" + name + "'");
    }
  }
}

// Progress from C++ threads to an optional Python callable; Ctrl-C is
// checked at the same points. Either raising stops the C++ work with the
// Python error.
// The C++ side reports thousands of steps; Python hears a new stage, its
// end, and otherwise at most every 50 ms (taking the GIL costs).
class Progress {
 public:
  explicit Progress(py::object callback) : callback_(std::move(callback)) {}
  void operator()(std::string_view stage, double fraction) const {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      const auto now = std::chrono::steady_clock::now();
      if (stage == last_stage_ && fraction < 1.0 && now - last_ < std::chrono::milliseconds(50)) return;
      last_stage_ = stage;
      last_ = now;
    }
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!callback_.is_none()) callback_(std::string(stage), fraction);
  }

 private:
  py::object callback_;
  mutable std::mutex mutex_;
  mutable std::string last_stage_;
  mutable std::chrono::steady_clock::time_point last_{};
};

struct SegmentationResult {
  std::shared_ptr<const Segmentation> seg;
  std::shared_ptr<const LoadedMesh> loaded;
  CcvtOptions options;
  std::vector<Eigen::Vector3d> generators, normals;
  std::vector<std::int32_t> generator_faces;
  std::vector<double> areas;
};

// The module's parts beyond module.cpp.
void bind_stages(py::module_& m);

}  // namespace coverpath::python
