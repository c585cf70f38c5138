// coverpath info: what is in a mesh file and what is wrong with it.
#include "cli.h"
#include "mesh_options.h"

#include "coverpath/io/json.h"

#include <cstdio>
#include <memory>
#include <sstream>

namespace coverpath::cli {
namespace {

std::string grouped(std::int64_t n) {
  std::string digits = std::to_string(n < 0 ? -n : n), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return n < 0 ? "-" + out : out;
}

std::string num(double x, int precision = 4) {
  std::ostringstream s;
  s.precision(precision);
  s << x;
  return s.str();
}

void print_report(const LoadedMesh& m, const MeshReport& r, const MeshReport* after) {
  const Eigen::Vector3d size = r.bbox_max - r.bbox_min;
  std::printf("%s\n", m.path.c_str());
  std::printf("  format       %s, %s bytes, read by %s\n", to_string(m.format), grouped(static_cast<std::int64_t>(m.file_bytes)).c_str(),
              m.reader.c_str());
  std::printf("  sha256       %s\n", m.sha256.c_str());
  std::printf("  units        %s (%s)\n", to_string(m.units), m.units_reason.c_str());
  std::printf("  size         %s x %s x %s m, diagonal %s m, area %s m^2\n", num(size.x()).c_str(),
              num(size.y()).c_str(), num(size.z()).c_str(), num(r.bbox_diagonal).c_str(), num(r.total_area).c_str());
  std::printf("  faces        %s\n", grouped(r.num_faces).c_str());
  std::printf("  vertices     %s (%s unreferenced)\n", grouped(r.num_vertices).c_str(),
              grouped(r.num_unreferenced_vertices).c_str());
  std::printf("  components   %s (largest %s faces)\n", grouped(r.num_components).c_str(),
              grouped(r.largest_component_faces).c_str());
  std::printf("  boundary     %s edges in %s loops\n", grouped(r.num_boundary_edges).c_str(),
              grouped(r.num_boundary_loops).c_str());
  std::printf("  non-manifold %s edges, %s vertices\n", grouped(r.num_nonmanifold_edges).c_str(),
              grouped(r.num_nonmanifold_vertices).c_str());
  std::printf("  degenerate   %s faces (%s with a repeated corner), %s duplicate faces\n",
              grouped(r.num_degenerate_faces).c_str(), grouped(r.num_repeated_index_faces).c_str(),
              grouped(r.num_duplicate_faces).c_str());
  std::printf("  orientation  %s\n", r.consistently_oriented
                                         ? "consistent"
                                         : ("inconsistent on " + grouped(r.num_inconsistent_edges) + " edges").c_str());
  std::printf("  closed       %s; Euler characteristic %s; genus %s\n", r.closed ? "yes" : "no",
              grouped(r.euler_characteristic).c_str(), r.genus ? grouped(*r.genus).c_str() : "undefined");
  for (const auto& note : m.notes) std::printf("  note         %s\n", note.c_str());
  for (const auto& a : m.repairs) std::printf("  repaired     %s: %s\n", a.what.c_str(), grouped(a.count).c_str());
  if (after != nullptr && m.repairs.empty()) std::printf("  repaired     nothing needed it\n");
  if (after != nullptr && !m.repairs.empty()) {
    std::printf("  after repair %s faces, %s vertices, %s components\n", grouped(after->num_faces).c_str(),
                grouped(after->num_vertices).c_str(), grouped(after->num_components).c_str());
  }
  std::printf("  verdict      %s\n", r.clean() ? "clean: closed, manifold, consistently oriented"
                                               : "see the counts above (docs/io.md explains each)");
}

}  // namespace

Runner add_info_command(CLI::App& app, const GlobalFlags& /*flags*/) {
  auto* command = app.add_subcommand("info", "Read a mesh and report its size, units and defects");
  auto input = std::make_shared<MeshInput>();
  auto as_json = std::make_shared<bool>(false);
  input->add_to(*command);
  command->add_flag("--json", *as_json, "Print the report as JSON on stdout (keys in docs/artifacts.md)");
  return [input, as_json]() {
    const LoadedMesh loaded = read_mesh(input->path, input->read_options());
    std::unique_ptr<MeshReport> after;
    if (input->repair) after = std::make_unique<MeshReport>(analyze_mesh(loaded.mesh));
    if (*as_json) {
      Json j;
      j["input"] = input_to_json(loaded);
      j["mesh"] = to_json(loaded.report);
      if (after) j["mesh_after_repair"] = to_json(*after);
      std::fputs(dump_json(j).c_str(), stdout);
    } else {
      print_report(loaded, loaded.report, after.get());
    }
    return 0;
  };
}

}  // namespace coverpath::cli
