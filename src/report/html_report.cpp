#include "coverpath/report/html_report.h"

#include "coverpath/core/exceptions.h"
#include "coverpath/robot/robot_io.h"
#include "coverpath/robot/serial_chain.h"
#include "coverpath/segment/segmentation_io.h"
#include "coverpath/version.h"
#include "detail/assets.h"

#include <openssl/evp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <span>
#include <string_view>

namespace coverpath {
namespace {

static_assert(std::endian::native == std::endian::little, "report.html's arrays are little-endian");

// A typed array as the viewer's decode() reads it: {dtype, count, base64}.
template <typename T>
Json blob(std::span<const T> values, const char* dtype) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
  const std::size_t n = values.size_bytes();
  // In chunks of whole 3-byte groups, so no length overflows OpenSSL's int.
  constexpr std::size_t kChunk = 3 << 20;
  std::string encoded(4 * ((n + 2) / 3) + 1, '\0');
  std::size_t out = 0;
  for (std::size_t at = 0; at < n; at += kChunk) {
    const std::size_t len = std::min(kChunk, n - at);
    out += static_cast<std::size_t>(EVP_EncodeBlock(reinterpret_cast<unsigned char*>(encoded.data()) + out, bytes + at,
                                                    static_cast<int>(len)));
  }
  encoded.resize(out);
  return {{"dtype", dtype}, {"count", values.size()}, {"base64", std::move(encoded)}};
}

Json blob(const std::vector<float>& v) { return blob(std::span<const float>(v), "float32"); }
Json blob(const std::vector<double>& v) { return blob(std::span<const double>(v), "float64"); }
Json blob(const std::vector<std::int32_t>& v) { return blob(std::span<const std::int32_t>(v), "int32"); }
Json blob(const std::vector<std::uint32_t>& v) { return blob(std::span<const std::uint32_t>(v), "uint32"); }
Json blob(const std::vector<std::uint8_t>& v) { return blob(std::span<const std::uint8_t>(v), "uint8"); }

void push(std::vector<float>& out, const Eigen::Vector3d& p) {
  out.push_back(static_cast<float>(p.x()));
  out.push_back(static_cast<float>(p.y()));
  out.push_back(static_cast<float>(p.z()));
}

Json column_major(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix4d m = pose.matrix();
  return std::vector<double>(m.data(), m.data() + 16);
}

Json mesh_data(const TriMesh& mesh) {
  std::vector<float> vertices;
  vertices.reserve(3 * static_cast<std::size_t>(mesh.num_vertices()));
  for (std::int32_t v = 0; v < mesh.num_vertices(); ++v) push(vertices, mesh.vertex(v));
  const FacesView f = mesh.faces();
  std::vector<std::uint32_t> faces(f.data(), f.data() + f.size());  // row-major: corner triples
  return {{"vertices", blob(vertices)}, {"faces", blob(faces)}};
}

Json cluster_data(const Segmentation& seg) {
  std::vector<float> generators;
  for (const Cluster& c : seg.clusters) push(generators, c.generator);
  std::vector<std::uint8_t> colours;
  for (const auto& rgb : cluster_colours(seg)) colours.insert(colours.end(), rgb.begin(), rgb.end());
  return {{"face_cluster", blob(seg.face_cluster)}, {"colours", blob(colours)}, {"generators", blob(generators)}};
}

// Bit 0: F_unreach (normal more than θ0 off the generator's); bit 1: no
// generator within r_c; bit 2: no planned viewpoint blows it; bit 3: the
// robot program does not clean it (metrics/delivered_coverage.h); bit 4: no
// nozzle pose can blow it.
std::vector<std::uint8_t> face_flags(const PlanResult& result, const PlanOptions& options) {
  const TriMesh& mesh = result.input.mesh;
  const Segmentation& seg = *result.segmentation;
  std::vector<std::uint8_t> flags = unreached_faces(mesh, seg.face_cluster, seg.clusters, options.nozzle.max_angle_rad);
  // Each per-face count that was computed marks the faces it leaves at zero.
  const auto mark_zero = [&flags](const auto& counts, std::uint8_t bit) {
    for (std::size_t f = 0; f < counts.size(); ++f) {
      if (counts[f] == 0) flags[f] |= bit;
    }
  };
  mark_zero(result.coverage_counts, 2);
  mark_zero(result.planned_counts, 4);
  mark_zero(result.delivered_counts, 8);
  for (std::size_t f = 0; f < result.unblowable.size(); ++f) {
    if (result.unblowable[f]) flags[f] |= 16;
  }
  return flags;
}

Json path_data(const CoverageTour& tour) {
  std::vector<float> points;
  for (const Eigen::Vector3d& p : tour.polyline) push(points, p);
  return {{"points", blob(points)}, {"part_starts", tour.polyline_part_starts}};
}

// The ray each viewpoint ends with and its status: 0 clear, 1 corrected,
// 2 occluded, 3 unrecoverable (the robot found no valid configuration for a
// ray the view stage had cleared or corrected).
Json viewpoint_data(const ViewResult& view, const RobotPlan* robot) {
  std::vector<float> tips, targets, angles, visibility;
  std::vector<std::uint8_t> status;
  Json reasons = Json::array();
  for (const Viewpoint& v : view.viewpoints) {
    const RobotViewpoint* r = robot ? &robot->viewpoints[v.cluster] : nullptr;
    // The ray the arm uses; the view stage's where the robot found none.
    angles.push_back(static_cast<float>(r && r->candidate >= 0 ? r->ray_angle_rad : v.ray_angle_rad));
    visibility.push_back(static_cast<float>(v.jet_visibility));
    reasons.push_back(r ? r->reason : std::string());
    std::uint8_t s = v.status == ViewStatus::kClear ? 0 : v.status == ViewStatus::kCorrected ? 1 : 2;
    Eigen::Vector3d tip = v.position;
    if (r && r->status == RobotStatus::kUnrecoverable) {
      if (s != 2) s = 3;
    } else if (r) {
      s = r->status == RobotStatus::kCorrected ? 1 : 0;
      tip = r->chosen_position;
    }
    push(tips, tip);
    push(targets, v.surface_point);
    status.push_back(s);
  }
  return {{"robot", robot != nullptr},
          {"tips", blob(tips)},
          {"targets", blob(targets)},
          {"status", blob(status)},
          {"ray_angle_rad", blob(angles)},
          {"jet_visibility", blob(visibility)},
          {"jet_visibility_computed", !view.face_seen.empty()},
          {"reasons", reasons}};
}

Json obstacle_data(const Obstacle& o) {
  Json j = {{"name", o.name}};
  switch (o.shape) {
    case Obstacle::Shape::kBox:
      j["shape"] = "box";
      j["pose"] = column_major(o.pose);
      j["size"] = json_vec3(o.size);
      break;
    case Obstacle::Shape::kCylinder:
      j["shape"] = "cylinder";
      j["pose"] = column_major(o.pose);
      j["radius"] = o.radius;
      j["length"] = o.length;
      break;
    case Obstacle::Shape::kMesh: {
      // Drawn as its bounding box.
      const Eigen::AlignedBox3d& box = o.mesh.bounding_box();
      Eigen::Isometry3d pose = o.pose;
      pose.translate(box.isEmpty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(box.center()));
      j["shape"] = "mesh";
      j["pose"] = column_major(pose);
      j["size"] = json_vec3(box.isEmpty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(box.sizes()));
      break;
    }
  }
  return j;
}

// The arm as the viewer poses it: frame k = frame k−1 · origin_k ·
// R(axis_k, q_k) · post_k, frame 0 the base and frame dof() the flange, the
// frames joint_frames() gives (a UR's DH frames, or a URDF arm's joint frames).
Json arm_joints(const ArmModel& arm) {
  Json joints = Json::array();
  const Eigen::Isometry3d identity = Eigen::Isometry3d::Identity();
  for (int k = 0; k < arm.dof(); ++k) {
    if (arm.chain != nullptr) {
      const ChainJoint& j = arm.chain->joints[static_cast<std::size_t>(k)];
      const bool last = k + 1 == arm.dof();
      joints.push_back({{"origin", column_major(j.origin)},
                        {"axis", json_vec3(j.axis)},
                        {"post", column_major(last ? arm.chain->tip : identity)}});
    } else {
      // DH: Rz(q) then, at q = 0, Tz(d) Tx(a) Rx(alpha).
      joints.push_back({{"origin", column_major(identity)},
                        {"axis", json_vec3(Eigen::Vector3d::UnitZ())},
                        {"post", column_major(dh_transform(arm, k, 0.0))}});
    }
  }
  return joints;
}

Json robot_data(const RobotPlan& plan, const Cell& cell) {
  Json capsules = Json::array();
  for (const LinkCapsule& c : cell.links) {
    capsules.push_back({{"name", c.name}, {"frame", c.frame}, {"a", json_vec3(c.a)}, {"b", json_vec3(c.b)}, {"radius", c.radius}});
  }
  // With setups the holder stands wherever each setup's part does (an
  // offset, `part.position: auto`), so each setup carries its own.
  const bool several = uses_setups(cell);
  Json obstacles = Json::array();
  for (const Obstacle& o : cell.obstacles) obstacles.push_back(obstacle_data(o));
  if (!several)
    if (const std::optional<Obstacle> holder = holder_obstacle(cell)) obstacles.push_back(obstacle_data(*holder));
  // One trajectory per setup, each with the part's pose in it; the page
  // starts with the first.
  Json setups = Json::array();
  for (const SetupPlan& sp : plan.setups) {
    std::vector<double> times, positions;
    for (const auto& [t, s] : trajectory_points(sp)) {
      times.push_back(t);
      positions.insert(positions.end(), s.position.data(), s.position.data() + s.position.size());
    }
    Json dwells = Json::array();
    for (const TimedMove& m : sp.moves) {
      if (m.viewpoint < 0) continue;
      dwells.push_back({{"cluster", m.viewpoint},
                        {"start_s", m.start_s},
                        {"duration_s", m.duration_s},
                        {"tcp", json_vec3(plan.viewpoints[m.viewpoint].tcp_in_base.translation())}});
    }
    const std::optional<Obstacle> holder = holder_obstacle(cell.in_setup(sp.setup));
    setups.push_back({{"label", sp.setup.label},
                      {"holder", holder ? obstacle_data(*holder) : Json()},
                      {"instruction", sp.instruction},
                      {"part_pose", column_major(sp.part_pose)},
                      {"execution_s", sp.execution_s},
                      {"trajectory", {{"times", blob(times)}, {"positions", blob(positions)}}},
                      {"dwells", std::move(dwells)}});
  }
  Json first = setups.front();
  Json j = {{"name", cell.robot.name},
            {"joints", arm_joints(cell.robot)},
            {"capsules", capsules},
            {"tool", {{"length", cell.tool.length_m}, {"radius", cell.tool.radius_m}}},
            {"obstacles", obstacles},
            {"execution_s", first["execution_s"]},
            {"trajectory", first["trajectory"]},
            {"dwells", first["dwells"]}};
  if (several) j["setups"] = std::move(setups);
  return j;
}

Json plot_data(const Segmentation& seg, CcvtMetric metric) {
  std::vector<double> areas;
  for (const Cluster& c : seg.clusters) areas.push_back(c.area_m2);
  return {{"metric", to_string(metric)},
          {"energy_history", seg.energy_history},
          {"best_iteration", seg.best_iteration},
          {"cluster_areas", blob(areas)},
          {"sigma_e", seg.metrics.sigma_e_m2},
          {"area_sd_m2", seg.metrics.area_sd_m2}};
}

// Fills the template's slots. The data goes inside a <script> element, so
// every '<', '>' and '&' (in JSON they occur only inside strings) is written
// as a JSON unicode escape: no name or path can end the element or change how the
// HTML parser reads it. The bundle is checked for the same at build time.
std::string page(const Json& data) {
  const std::string json = data.dump(-1, ' ', false, Json::error_handler_t::replace);
  std::string escaped;
  escaped.reserve(json.size() + 64);
  for (const char c : json) {
    if (c == '<') escaped += "\\u003c";
    else if (c == '>') escaped += "\\u003e";
    else if (c == '&') escaped += "\\u0026";
    else escaped += c;
  }
  std::string html(detail::report_template());
  const auto fill = [&](std::string_view slot, std::string_view content) {
    const std::size_t at = html.find(slot);
    if (at == std::string::npos) throw Error(ErrorKind::kInternal, "report template lacks the slot " + std::string(slot));
    html.replace(at, slot.size(), content);
  };
  // Script first: the data may contain the slot names.
  fill("/*@COVERPATH_SCRIPT@*/", detail::report_script());
  fill("/*@COVERPATH_STYLE@*/", detail::report_style());
  fill("/*@COVERPATH_DATA@*/", escaped);
  return html;
}

}  // namespace

Json plan_report_data(const PlanResult& result, const PlanOptions& options, const Json& report,
                      std::int32_t max_faces) {
  const TriMesh& mesh = result.input.mesh;
  Json data;
  data["title"] = result.input.path.filename().string();
  data["subtitle"] = std::to_string(mesh.num_faces()) + " faces · " + std::string(to_string(result.input.units)) + (result.input.units != Units::kMetres ? " (converted to m)" : "") +
                     " · coverpath " + kVersion;
  data["report"] = report;
  if (mesh.num_faces() > max_faces) {
    // A page this large would not open; the numbers still show.
    data["mesh_left_out"] = "the part has " + std::to_string(mesh.num_faces()) + " faces, more than the " +
                            std::to_string(max_faces) + " the 3D view takes; open clusters.ply in a mesh viewer";
    return data;
  }
  data["mesh"] = mesh_data(mesh);
  if (result.robot) data["part_pose"] = column_major(result.robot->setups.front().part_pose);
  if (result.segmentation) {
    data["clusters"] = cluster_data(*result.segmentation);
    data["face_flags"] = blob(face_flags(result, options));
    data["coverage_known"] = !result.coverage_counts.empty();  // bit 1 means something
    data["planned_known"] = !result.planned_counts.empty();    // bit 2
    data["delivered_known"] = !result.delivered_counts.empty();  // bit 3
    data["unblowable_known"] = !result.unblowable.empty();  // bit 4
    data["plots"] = plot_data(*result.segmentation, options.segment.metric);
  }
  if (result.tour) data["path"] = path_data(*result.tour);
  if (result.view) data["viewpoints"] = viewpoint_data(*result.view, result.robot ? &*result.robot : nullptr);
  if (result.robot) data["robot"] = robot_data(*result.robot, options.cell);
  return data;
}

std::string plan_report_html(const PlanResult& result, const PlanOptions& options, const Json& report) {
  return page(plan_report_data(result, options, report));
}

std::string table1_report_html(const Json& table1, const std::string& title) {
  Json data;
  data["title"] = title;
  data["subtitle"] = std::string("Table I of Do & Pham with the paper's parameters · coverpath ") + kVersion;
  data["table1"] = table1;
  return page(data);
}

}  // namespace coverpath
